#pragma once

// Encoders for each image format; internal to the pt library. Each writes the whole image to an
// open stdio stream and throws pt::ImageError on failure, leaving file handling to image_io.cpp.

#include <cstdint>
#include <cstdio>
#include <vector>

#include <pt/framebuffer.hpp>
#include <pt/image_io.hpp>

namespace pt::detail {

/// Writes an 8-bit RGB PNG.
void write_png(std::FILE* file, const DisplayImage& image);

/// Writes a binary P6 PPM.
void write_ppm(std::FILE* file, const DisplayImage& image);

/// Writes a little-endian RGB PFM.
void write_pfm(std::FILE* file, const Framebuffer& framebuffer);

}  // namespace pt::detail
