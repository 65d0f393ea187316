#include "row_codec.hpp"

#include <array>
#include <cstring>
#include <stdexcept>

#include <pt/checksum.hpp>
#include <pt/image_io.hpp>

namespace pt::app {

RowPrecision row_precision_for(const std::optional<std::filesystem::path>& output) {
    if (!output)
        return RowPrecision::digest;
    return image_format_for(*output) == ImageFormat::pfm ? RowPrecision::linear32 : RowPrecision::display8;
}

std::string to_string(RowPrecision precision) {
    switch (precision) {
        case RowPrecision::linear64:
            return "linear64";
        case RowPrecision::linear32:
            return "linear32";
        case RowPrecision::display8:
            return "display8";
        case RowPrecision::digest:
            return "digest";
    }
    return "?";
}

std::size_t bytes_per_pixel(RowPrecision precision) {
    switch (precision) {
        case RowPrecision::linear64:
            return 3 * sizeof(double);
        case RowPrecision::linear32:
            return 3 * sizeof(float);
        case RowPrecision::display8:
            return 3;
        case RowPrecision::digest:
            return 0;
    }
    return 0;
}

std::size_t encoded_row_bytes(std::size_t width, RowPrecision precision) {
    return sizeof(std::uint64_t) + width * bytes_per_pixel(precision);
}

std::vector<std::uint8_t> encode_row(std::span<const Vec3> row, RowPrecision precision) {
    std::vector<std::uint8_t> out(encoded_row_bytes(row.size(), precision));
    const std::uint64_t digest = row_digest(row);
    std::memcpy(out.data(), &digest, sizeof digest);
    std::uint8_t* pixels = out.data() + sizeof digest;
    switch (precision) {
        case RowPrecision::linear64:
            std::memcpy(pixels, row.data(), row.size_bytes());
            break;
        case RowPrecision::linear32:
            for (const Vec3& p : row) {
                // The narrowing write_pfm() does: the file's floats are these.
                const std::array<float, 3> channels = {static_cast<float>(p.x), static_cast<float>(p.y),
                                                       static_cast<float>(p.z)};
                std::memcpy(pixels, channels.data(), sizeof channels);
                pixels += sizeof channels;
            }
            break;
        case RowPrecision::display8:
            for (const Vec3& p : row) {
                *pixels++ = to_display_byte(p.x);
                *pixels++ = to_display_byte(p.y);
                *pixels++ = to_display_byte(p.z);
            }
            break;
        case RowPrecision::digest:
            break;
    }
    return out;
}

std::uint64_t encoded_row_digest(std::span<const std::uint8_t> encoded) {
    if (encoded.size() < sizeof(std::uint64_t))
        throw std::invalid_argument("an encoded row of " + std::to_string(encoded.size()) +
                                    " bytes has no digest");
    std::uint64_t digest = 0;
    std::memcpy(&digest, encoded.data(), sizeof digest);
    return digest;
}

}  // namespace pt::app
