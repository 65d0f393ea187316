#pragma once

#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include <pt/framebuffer.hpp>

namespace pt {

/// File formats the renderer writes.
enum class ImageFormat {
    png,  ///< 8-bit RGB PNG, gamma-encoded with to_display_byte().
    ppm,  ///< Binary (P6) portable pixmap, the same 8-bit values as the PNG.
    pfm,  ///< Portable float map: linear 32-bit floats, little-endian, rows bottom to top.
};

/// The format named by the extension of `path` (.png, .ppm or .pfm, any letter case); throws
/// pt::ImageError for any other extension.
ImageFormat image_format_for(const std::filesystem::path& path);

/// smallpt's display conversion of a linear value: int(pow(clamp(v, 0, 1), 1 / 2.2) * 255 + 0.5).
std::uint8_t to_display_byte(double value);

/// An image at display precision: what PNG and PPM store, 8-bit RGB (to_display_byte() of each
/// linear value), top row first, 3 bytes a pixel.
struct DisplayImage {
    int width = 0;                  ///< Pixels per row.
    int height = 0;                 ///< Rows.
    std::vector<std::uint8_t> rgb;  ///< width * height * 3 bytes.
};

/// `framebuffer` at display precision.
DisplayImage to_display_image(const Framebuffer& framebuffer);

/// Writes `framebuffer` to `path` in the format its extension names.
///
/// The image is first written to a temporary file in the same directory and then renamed over
/// `path`, so `path` is either left as it was or replaced by a complete image; the temporary file
/// is removed on failure. Throws pt::ImageError (one sentence) on any failure.
void write_image(const Framebuffer& framebuffer, const std::filesystem::path& path);

/// Writes `image` to `path` as write_image() writes a framebuffer with those display values: the very
/// bytes for .png and .ppm; throws pt::ImageError for .pfm (linear values, which `image` no longer has)
/// or any other extension.
void write_image(const DisplayImage& image, const std::filesystem::path& path);

/// Writes `contents` to `path` the same way: through a temporary file renamed over `path`, so that
/// `path` is never left half-written. Throws pt::ImageError on any failure.
void write_text_file(const std::filesystem::path& path, std::string_view contents);

/// Reads an RGB portable float map ("PF", either byte order); throws pt::ImageError if it cannot.
/// The floats are widened to double and the rows put back top first.
Framebuffer read_pfm(const std::filesystem::path& path);

}  // namespace pt
