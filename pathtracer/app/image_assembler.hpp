#pragma once
// Rank 0's image, made from rows as they travel (row_codec.hpp): each row's digest, for the checksum
// of the full-precision image, and its pixels at the precision the output needs, for the file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <vector>

#include <pt/framebuffer.hpp>
#include <pt/image_io.hpp>

#include "row_codec.hpp"

namespace pt::app {

/// A width x height image whose rows arrive encoded at one RowPrecision, each once, in any order.
class ImageAssembler {
public:
    /// An image with no rows yet; throws pt::SettingsError unless both sizes are positive.
    ImageAssembler(int width, int height, RowPrecision precision);

    /// Row `y`, encoded by encode_row() at this image's precision. Throws std::invalid_argument if its
    /// size is not that of such a row or `y` is not a row of the image.
    void add_row(int y, std::span<const std::uint8_t> encoded);

    /// Every row's digest, top row first (0 for rows not yet in).
    [[nodiscard]] const std::vector<std::uint64_t>& row_digests() const { return _digests; }
    /// pt::checksum() of the full-precision image, from the digests alone: complete once every row is in.
    [[nodiscard]] std::uint64_t checksum() const;
    /// The precision rows arrive at.
    [[nodiscard]] RowPrecision precision() const { return _precision; }

    /// Writes the image to `path` (write_image()): .png and .ppm need display8 or better, .pfm
    /// linear32 or better; throws pt::ImageError otherwise or if writing fails.
    void write(const std::filesystem::path& path) const;

    /// The linear image (linear64: bit for bit the render's; linear32: its floats widened), or nothing
    /// at display8 and digest.
    [[nodiscard]] const std::optional<Framebuffer>& linear() const { return _linear; }

private:
    int _width;
    int _height;
    RowPrecision _precision;
    std::vector<std::uint64_t> _digests;
    std::optional<Framebuffer> _linear;    // linear64, linear32
    std::optional<DisplayImage> _display;  // display8
};

}  // namespace pt::app
