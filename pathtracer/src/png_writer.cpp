#include <string>

#include <png.h>
#include <pt/error.hpp>

#include "image_formats.hpp"

namespace pt::detail {

void write_png(std::FILE* file, const DisplayImage& display) {
    // libpng's simplified API reports errors through `image.message` instead of longjmp, which
    // would skip C++ destructors.
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    image.width = static_cast<png_uint_32>(display.width);
    image.height = static_cast<png_uint_32>(display.height);
    image.format = PNG_FORMAT_RGB;
    const int ok = png_image_write_to_stdio(&image, file, 0, display.rgb.data(), 0, nullptr);
    const std::string message = image.message;
    png_image_free(&image);
    if (ok == 0) {
        throw ImageError("libpng could not encode the image: " + message + ".");
    }
}

}  // namespace pt::detail
