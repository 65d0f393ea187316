#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>

#include <pt/intrinsics_warnings.hpp>

PT_BEGIN_INTRINSICS_HEADERS
#include <experimental/simd>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
PT_END_INTRINSICS_HEADERS

#include <pt/vec3.hpp>

namespace pt {

// SIMD lanes
// ==========
// The packet integrator follows several paths side by side, one per lane of a SIMD register, with
// std::experimental::simd (the Parallelism TS 2, shipped with GCC's libstdc++): explicit vector code
// that reads like scalar code, without an extra dependency, and whose width follows the -march the
// renderer is built for (PT_ARCH): 2 doubles for x86-64 (SSE2), 4 for x86-64-v3 (AVX2), 8 for
// x86-64-v4 (AVX-512).
//
// Why the bits do not depend on the width: every lane performs the same IEEE-754 operations in the
// same order as the scalar reference (integrator.cpp), and + - * / and sqrt are correctly rounded
// whatever the register they run in; -ffp-contract=off keeps a*b+c from becoming one FMA. Lanes
// never exchange values (no horizontal sums reach a pixel), so a lane computes what the scalar code
// computes for the same path.

namespace stdx = std::experimental;

/// One double per lane, as wide as the target's native vectors.
using Lanes = stdx::native_simd<double>;
/// One flag per lane.
using LaneMask = Lanes::mask_type;
/// One unsigned 64-bit integer per lane, as many lanes as Lanes.
using LaneU64 = stdx::rebind_simd_t<std::uint64_t, Lanes>;
/// A point, direction or colour per lane.
using LaneVec3 = BasicVec3<Lanes>;

/// The number of paths the packet integrator follows side by side.
inline constexpr std::size_t kLaneCount = Lanes::size();

/// `a` where `mask` is set, else `b` (the lane-wise `mask ? a : b`).
inline Lanes select(const LaneMask& mask, const Lanes& a, const Lanes& b) {
    Lanes result = b;
    stdx::where(mask, result) = a;
    return result;
}

/// `a` where `mask` is set, else `b`, component by component.
inline LaneVec3 select(const LaneMask& mask, const LaneVec3& a, const LaneVec3& b) {
    return {select(mask, a.x, b.x), select(mask, a.y, b.y), select(mask, a.z, b.z)};
}

// Exact conversions between integers below 2^52 and doubles, by the exponent trick: the double
// 2^52 + v has v as its mantissa bits. The TS's static_simd_cast compiles to one instruction only with
// AVX-512DQ; with AVX2 or SSE2 GCC converts lane by lane through scalar registers, which cost the
// x86-64-v3 build half its speed.
inline constexpr double kTwoTo52 = 0x1p52;
inline constexpr std::uint64_t kTwoTo52Bits = 0x4330000000000000u;

/// The double equal to each lane of `v`; every lane must be below 2^52.
inline Lanes to_lanes_exact(const LaneU64& v) { return std::bit_cast<Lanes>(v | kTwoTo52Bits) - kTwoTo52; }

/// The integer equal to each lane of `v`; every lane must be an integer in [0, 2^52).
inline LaneU64 to_u64_exact(const Lanes& v) { return std::bit_cast<LaneU64>(v + kTwoTo52) ^ kTwoTo52Bits; }

/// floor(v) per lane, exactly, for 0 <= v < 2^51: round to nearest by the exponent trick, then step
/// down where that rounded up.
inline Lanes floor_nonnegative(const Lanes& v) {
    const Lanes nearest = (v + kTwoTo52) - kTwoTo52;
    return select(nearest > v, nearest - 1.0, nearest);
}

/// The 64-bit products of the low 32 bits of each lane of `a` and the 32-bit constant `m`.
///
/// One PMULUDQ per vector: the TS has no widening multiply, and its 64-bit one becomes a long
/// shift-and-add sequence on AVX2 (the lane values' upper halves are not known to be zero).
/// (The constant goes in as a broadcast LaneU64: GCC 12's _mm512_set1_epi64 trips its own
/// -Wmaybe-uninitialized, GCC bug 105593.)
inline LaneU64 mul_32x32(const LaneU64& a, std::uint32_t m) {
#if !defined(__x86_64__)
    return (a & 0xffffffffu) * LaneU64(m);
#elif defined(__AVX512F__)
    static_assert(kLaneCount == 8);
    return LaneU64(_mm512_mul_epu32(static_cast<__m512i>(a), static_cast<__m512i>(LaneU64(m))));
#elif defined(__AVX2__)
    static_assert(kLaneCount == 4);
    return LaneU64(_mm256_mul_epu32(static_cast<__m256i>(a), static_cast<__m256i>(LaneU64(m))));
#elif defined(__SSE2__)
    static_assert(kLaneCount == 2);
    return LaneU64(_mm_mul_epu32(static_cast<__m128i>(a), static_cast<__m128i>(LaneU64(m))));
#else
    return (a & 0xffffffffu) * LaneU64(m);
#endif
}

/// Lane `lane` of `v` as a scalar vector.
inline Vec3 lane(const LaneVec3& v, std::size_t lane) { return {v.x[lane], v.y[lane], v.z[lane]}; }

/// Sets lane `lane` of `v` to `value`.
inline void set_lane(LaneVec3& v, std::size_t lane, const Vec3& value) {
    v.x[lane] = value.x;
    v.y[lane] = value.y;
    v.z[lane] = value.z;
}

/// The largest component per lane, with the comparisons of max_component(const Vec3&).
inline Lanes max_component(const LaneVec3& a) {
    const Lanes xy = select(a.x > a.y, a.x, a.y);
    return select(xy > a.z, xy, a.z);
}

/// Per lane: every component exactly zero.
inline LaneMask is_black(const LaneVec3& a) { return a.x == 0.0 && a.y == 0.0 && a.z == 0.0; }

}  // namespace pt
