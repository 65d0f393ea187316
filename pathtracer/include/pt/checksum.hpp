#pragma once

#include <cstdint>
#include <span>
#include <string>

#include <pt/framebuffer.hpp>
#include <pt/scene.hpp>

namespace pt {

/// XXH64 (seed 0) of one row's linear doubles, as raw bytes, left to right.
std::uint64_t row_digest(std::span<const Vec3> row);

/// XXH64 (seed 0) of the rows' digests (row_digest), as raw 8-byte words, top row first: the image
/// checksum made from digests alone, so that a rank holding only each row's digest (the rows having
/// travelled at display precision) still computes the checksum of the full-precision image.
std::uint64_t combine_row_digests(std::span<const std::uint64_t> digests);

/// The checksum of the framebuffer's linear doubles: combine_row_digests() of every row's
/// row_digest(), top row first.
///
/// Equal checksums mean (barring collisions) bit-identical renders; the value depends on the host's
/// byte order (little-endian on every platform we run on). (Before the rows' digests, it was XXH64 of
/// the whole framebuffer at once, which only a rank holding every double can compute.)
std::uint64_t checksum(const Framebuffer& framebuffer);

/// XXH64 (seed 0) of every number of `scene` (each sphere's radius, centre, emission, colour and
/// material, then the camera's origin, direction and film scale, then every number of each cylinder
/// and each triangle, meshes' included, then each motion's sphere, axis, amplitude, period and
/// phase), in order: equal digests mean the same scene bit for bit. Ranks compare it before
/// rendering, so that none renders another scene.
std::uint64_t checksum(const Scene& scene);

/// `value` as exactly 16 lowercase hexadecimal digits.
std::string to_hex(std::uint64_t value);

}  // namespace pt
