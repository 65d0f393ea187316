#pragma once
// A rendered row as it travels from the rank that rendered it to rank 0: the digest of its
// full-precision pixels (pt::row_digest) and its pixels at the precision the output needs, no more.
// So a 3840-pixel row for a PNG is 11,528 bytes instead of 92,160, and for --checksum alone 8 bytes,
// while rank 0 still computes the full-precision image's checksum from the digests.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <pt/vec3.hpp>

namespace pt::app {

/// How much of each pixel a row carries besides its digest.
enum class RowPrecision {
    linear64,  ///< the linear doubles themselves (24 bytes a pixel): for callers that need the framebuffer
    linear32,  ///< linear 32-bit floats (12 bytes a pixel): all a PFM stores
    display8,  ///< 8-bit display RGB, to_display_byte() (3 bytes a pixel): all a PNG or PPM stores
    digest,    ///< no pixels (0 bytes): for --checksum without an image
};

/// The precision an image written to `output` needs: display8 for .png and .ppm, linear32 for .pfm,
/// digest without an output. Throws pt::ImageError for any other extension.
RowPrecision row_precision_for(const std::optional<std::filesystem::path>& output);

/// The precision's name: "linear64", "linear32", "display8" or "digest".
std::string to_string(RowPrecision precision);

/// Bytes a pixel takes at `precision`.
std::size_t bytes_per_pixel(RowPrecision precision);

/// Bytes of an encoded row of `width` pixels: 8 (the digest) + width * bytes_per_pixel().
std::size_t encoded_row_bytes(std::size_t width, RowPrecision precision);

/// `row` as it travels: its 8-byte digest (host byte order), then its pixels at `precision`, left to right.
std::vector<std::uint8_t> encode_row(std::span<const Vec3> row, RowPrecision precision);

/// The digest at the front of an encoded row; throws std::invalid_argument if `encoded` is shorter.
std::uint64_t encoded_row_digest(std::span<const std::uint8_t> encoded);

}  // namespace pt::app
