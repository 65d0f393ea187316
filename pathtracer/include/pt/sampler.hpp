#pragma once

#include <array>
#include <cstdint>

#include <pt/intrinsics_warnings.hpp>

PT_BEGIN_INTRINSICS_HEADERS
#include <Random123/philox.h>  // pulls in the x86 intrinsics headers
PT_END_INTRINSICS_HEADERS

namespace pt {

// Determinism contract
// ====================
// Every random number the renderer uses is a pure function of where it is used:
//
//     u = F(pixel x, pixel y, sub-pixel, sample, dimension, frame)
//
// F is Philox4x32-10 (J. K. Salmon, M. A. Moraes, R. O. Dror, D. E. Shaw, "Parallel Random Numbers:
// As Easy as 1, 2, 3", SC 2011; Random123's philox.h) used as a keyed counter-based generator:
//
//     key     = { x, y }
//     counter = { sub-pixel, sample, dimension / 2, frame }
//
// with (x, y) the pixel in camera coordinates (y = 0 is the bottom row), sub-pixel = 2 * sy + sx
// in 0..3, sample in 0..spp/4-1, and frame the index of the animation frame (RenderSettings::frame;
// 0 for a still image, so a still and frame 0 of an animation draw the very same numbers). Each
// frame gets numbers of its own, so the noise of an animation is not frozen while things move.
//
// One Philox block yields four 32-bit words r0..r3, turned into two doubles with 53 random bits:
//
//     u_even = ((r0 << 21) | (r1 >> 11)) * 2^-53,   u_odd = ((r2 << 21) | (r3 >> 11)) * 2^-53,
//
// so every u is a multiple of 2^-53 in [0, 1). Dimension 2k uses u_even of block k, 2k+1 u_odd.
//
// The dimension is the index of the draw within one camera sample: 0 and 1 jitter the camera ray,
// then each bounce takes what it needs (Russian roulette 1, a diffuse bounce 2, a glass choice 1;
// a path that reaches a black surface ends before drawing). When a path splits at glass, the
// branches are followed depth first in a fixed order (reflection before refraction) and keep
// counting from where the previous branch stopped, so every branch draws from its own dimensions
// and the count never depends on timing.
//
// Nothing is shared between pixels, samples, threads or ranks: no generator state survives a camera
// sample. A pixel's value therefore depends only on the scene, the image size (through the camera),
// the sample count, the frame and the pixel itself, never on the thread count, the order rows are
// rendered in or the process that renders them.
//
// Across machines, the arithmetic is kept just as reproducible: only IEEE-754 + - * / and sqrt
// reach the framebuffer (no libm sin/cos, see trig.hpp), compiled with -ffp-contract=off and never
// -ffast-math, so the same source gives the same bits on x86-64, AArch64 or any target that
// evaluates doubles in double precision (FLT_EVAL_METHOD 0). Only the 8-bit PNG/PPM conversion
// uses libm's pow; the linear framebuffer and its checksum do not depend on it.

/// Identifies one camera sample: the key of its random stream (see the determinism contract above).
struct SampleKey {
    std::uint32_t x = 0;         ///< Pixel column.
    std::uint32_t y = 0;         ///< Pixel row in camera coordinates (0 = bottom).
    std::uint32_t subpixel = 0;  ///< 2 * sy + sx, in 0..3.
    std::uint32_t sample = 0;    ///< Sample index within the sub-pixel.
    std::uint32_t frame = 0;     ///< Animation frame (0 for a still image).
};

/// The two uniform numbers of Philox block `block` of stream `key`: dimensions 2*block and 2*block+1.
inline std::array<double, 2> philox_uniform_pair(const SampleKey& key, std::uint32_t block) {
    using Philox = r123::Philox4x32;
    const Philox::key_type k = {{key.x, key.y}};
    const Philox::ctr_type c = {{key.subpixel, key.sample, block, key.frame}};
    const Philox::ctr_type r = Philox{}(c, k);
    constexpr double kTwoToMinus53 = 0x1p-53;
    const auto to_unit = [](std::uint32_t hi, std::uint32_t lo) {
        return static_cast<double>((static_cast<std::uint64_t>(hi) << 21) | (lo >> 11)) * kTwoToMinus53;
    };
    return {to_unit(r[0], r[1]), to_unit(r[2], r[3])};
}

/// The uniform random numbers of one camera sample, handed out dimension by dimension.
///
/// Cheap to construct (no state beyond the key and the current block); not shared between threads.
class PathSampler {
public:
    /// The stream of camera sample `key`, positioned at dimension 0.
    explicit PathSampler(const SampleKey& key) : _key(key) {}

    /// The number for the next dimension, in [0, 1), a multiple of 2^-53.
    double next() {
        if ((_dimension & 1u) == 0) {
            _pair = philox_uniform_pair(_key, _dimension >> 1);
        }
        return _pair[_dimension++ & 1u];
    }

    /// How many numbers have been drawn so far, i.e. the dimension the next call to next() uses.
    std::uint32_t dimension() const { return _dimension; }

private:
    SampleKey _key;
    std::uint32_t _dimension = 0;
    std::array<double, 2> _pair{};
};

}  // namespace pt
