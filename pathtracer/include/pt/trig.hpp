#pragma once

#include <array>
#include <cstddef>

namespace pt {

/// Cosine and sine of one angle.
struct CosSin {
    double cos = 1.0;  ///< Cosine.
    double sin = 0.0;  ///< Sine.
};

/// The Taylor polynomials of cos_sin_turns(): sin x and cos x for |x| <= pi/4, to well under an ulp.
///
/// A template so that the packet integrator evaluates the very same operations per SIMD lane.
template <class T>
void sin_cos_taylor(const T& x, T& sin_x, T& cos_x) {
    const T x2 = x * x;
    // sin x = x (1 - x^2/3! + x^4/5! - ...), cos x = 1 - x^2/2! + x^4/4! - ..., by Horner's rule in
    // x^2; the first omitted terms are below 5e-17 relative for |x| <= pi/4.
    // clang-format off
    constexpr std::array kSin = {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800,
                               1.0 / 6227020800, -1.0 / 1307674368000};
    constexpr std::array kCos = {1.0, -1.0 / 2, 1.0 / 24, -1.0 / 720, 1.0 / 40320, -1.0 / 3628800,
                               1.0 / 479001600, -1.0 / 87178291200, 1.0 / 20922789888000};
    // clang-format on
    T s = kSin.back();
    for (std::size_t i = kSin.size() - 1; i-- > 0;) {
        s = s * x2 + kSin[i];
    }
    sin_x = s * x;
    T c = kCos.back();
    for (std::size_t i = kCos.size() - 1; i-- > 0;) {
        c = c * x2 + kCos[i];
    }
    cos_x = c;
}

/// Half pi rounded to double: one quarter turn in radians.
inline constexpr double kQuarterTurn = 1.5707963267948966;

/// cos(2 pi u) and sin(2 pi u) for u in [0, 1), to within a few ulp, computed with + - * only.
///
/// Why not std::sin/std::cos: libm may pick a different code path per CPU (glibc dispatches to FMA
/// variants at run time), so the same binary could produce different bits on different machines.
/// Basic IEEE-754 operations (with -ffp-contract=off) give the same result everywhere, which the
/// determinism contract needs. The argument is reduced exactly in turns (u * 4 and its rounding
/// are exact for the multiples of 2^-53 the sampler produces), then Taylor polynomials, exact to
/// well under an ulp on [-pi/4, pi/4], are evaluated and rotated into the right quadrant.
inline CosSin cos_sin_turns(double u) {
    const double quarters = u * 4.0;
    // Nearest quarter turn, 0..4: truncating quarters + 0.5 (exact here) is floor, as u >= 0.
    const int quadrant = static_cast<int>(quarters + 0.5);  // NOLINT(bugprone-incorrect-roundings)
    const double x = (quarters - quadrant) * kQuarterTurn;  // exact difference; |x| <= pi/4
    double s = 0.0;
    double c = 0.0;
    sin_cos_taylor(x, s, c);
    switch (quadrant & 3) {
        case 0:
            return {c, s};
        case 1:
            return {-s, c};
        case 2:
            return {-c, -s};
        default:
            return {s, -c};
    }
}

}  // namespace pt
