#include "image_assembler.hpp"

#include <array>
#include <cstring>
#include <stdexcept>
#include <string>

#include <pt/checksum.hpp>
#include <pt/error.hpp>

namespace pt::app {

ImageAssembler::ImageAssembler(int width, int height, RowPrecision precision)
    : _width(width), _height(height), _precision(precision) {
    Framebuffer sized(width, height);  // checks the sizes
    _digests.assign(static_cast<std::size_t>(height), 0);
    if (precision == RowPrecision::linear64 || precision == RowPrecision::linear32)
        _linear.emplace(std::move(sized));
    else if (precision == RowPrecision::display8)
        _display.emplace(DisplayImage{width, height, std::vector<std::uint8_t>(sized.size() * 3)});
}

void ImageAssembler::add_row(int y, std::span<const std::uint8_t> encoded) {
    const auto width = static_cast<std::size_t>(_width);
    if (y < 0 || y >= _height)
        throw std::invalid_argument("row " + std::to_string(y) + " is not in an image of " +
                                    std::to_string(_height) + " rows");
    if (encoded.size() != encoded_row_bytes(width, _precision))
        throw std::invalid_argument("a " + to_string(_precision) + " row of " + std::to_string(width) +
                                    " pixels has " + std::to_string(encoded_row_bytes(width, _precision)) +
                                    " bytes, not " + std::to_string(encoded.size()));
    _digests[static_cast<std::size_t>(y)] = encoded_row_digest(encoded);
    const std::uint8_t* pixels = encoded.data() + sizeof(std::uint64_t);
    switch (_precision) {
        case RowPrecision::linear64:
            std::memcpy(_linear->row(y).data(), pixels, width * sizeof(Vec3));
            break;
        case RowPrecision::linear32: {
            const std::span<Vec3> row = _linear->row(y);
            for (std::size_t x = 0; x < width; ++x) {
                std::array<float, 3> channels{};
                std::memcpy(channels.data(), pixels + x * sizeof channels, sizeof channels);
                row[x] = {channels[0], channels[1], channels[2]};
            }
            break;
        }
        case RowPrecision::display8:
            std::memcpy(_display->rgb.data() + static_cast<std::size_t>(y) * width * 3, pixels, width * 3);
            break;
        case RowPrecision::digest:
            break;
    }
}

std::uint64_t ImageAssembler::checksum() const { return combine_row_digests(_digests); }

void ImageAssembler::write(const std::filesystem::path& path) const {
    if (_display) {
        write_image(*_display, path);
        return;
    }
    if (!_linear)
        throw ImageError("Cannot write '" + path.string() +
                         "': only the rows' digests were rendered for it.");
    if (_precision == RowPrecision::linear32 && image_format_for(path) != ImageFormat::pfm) {
        // Widened floats would round to other display bytes now and then: only the PFM they came for.
        throw ImageError("Cannot write '" + path.string() + "': its rows came as floats for a PFM.");
    }
    write_image(*_linear, path);
}

}  // namespace pt::app
