#pragma once

#include <cstdint>
#include <string>

#include <pt/framebuffer.hpp>
#include <pt/scene.hpp>

namespace pt {

/// XXH64 (seed 0) of the framebuffer's linear doubles, as raw bytes in row-major order, top row first.
///
/// Equal checksums mean (barring collisions) bit-identical renders; the value depends on the host's
/// byte order (little-endian on every platform we run on).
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
