#include <cstdio>

#include <pt/error.hpp>

#include "image_formats.hpp"

namespace pt::detail {

void write_ppm(std::FILE* file, const DisplayImage& display) {
    if (std::fprintf(file, "P6\n%d %d\n255\n", display.width, display.height) < 0 ||
        std::fwrite(display.rgb.data(), 1, display.rgb.size(), file) != display.rgb.size()) {
        throw ImageError("Writing the PPM data failed.");
    }
}

}  // namespace pt::detail
