#pragma once

#include <cmath>

namespace pt {

/// A 3-vector of `T`, used for points, directions and RGB colours alike (as in smallpt).
///
/// `T` is double (Vec3) or a pack of doubles, one per SIMD lane (LaneVec3 in lanes.hpp), so that
/// the one formula written here computes the same bits for one path or for several side by side.
template <class T>
struct BasicVec3 {
    T x = 0.0;  ///< First component (red for colours).
    T y = 0.0;  ///< Second component (green for colours).
    T z = 0.0;  ///< Third component (blue for colours).

    /// Component-wise sum.
    friend constexpr BasicVec3 operator+(const BasicVec3& a, const BasicVec3& b) {
        return {a.x + b.x, a.y + b.y, a.z + b.z};
    }
    /// Component-wise difference.
    friend constexpr BasicVec3 operator-(const BasicVec3& a, const BasicVec3& b) {
        return {a.x - b.x, a.y - b.y, a.z - b.z};
    }
    /// Negation.
    friend constexpr BasicVec3 operator-(const BasicVec3& a) { return {-a.x, -a.y, -a.z}; }
    /// Scaling by a scalar.
    friend constexpr BasicVec3 operator*(const BasicVec3& a, const T& s) {
        return {a.x * s, a.y * s, a.z * s};
    }
    /// Scaling by a scalar.
    friend constexpr BasicVec3 operator*(const T& s, const BasicVec3& a) { return a * s; }
    /// Component-wise (Hadamard) product, used to filter a colour by a reflectance.
    friend constexpr BasicVec3 operator*(const BasicVec3& a, const BasicVec3& b) {
        return {a.x * b.x, a.y * b.y, a.z * b.z};
    }

    /// In-place component-wise sum.
    constexpr BasicVec3& operator+=(const BasicVec3& b) {
        x += b.x;
        y += b.y;
        z += b.z;
        return *this;
    }

    /// Exact component-wise equality (bitwise for non-NaN values; used by determinism checks).
    /// Deleted for lane packs, whose comparisons give masks.
    friend bool operator==(const BasicVec3& a, const BasicVec3& b) = default;
};

/// The renderer's scalar vector: a point, direction or colour of one path.
using Vec3 = BasicVec3<double>;

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");

/// Dot product.
template <class T>
constexpr T dot(const BasicVec3<T>& a, const BasicVec3<T>& b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

/// Cross product (right-handed).
template <class T>
constexpr BasicVec3<T> cross(const BasicVec3<T>& a, const BasicVec3<T>& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/// Euclidean length.
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }

/// Unit vector along `a`; multiplies by the reciprocal length, as smallpt does. `a` must be non-zero.
template <class T>
BasicVec3<T> normalize(const BasicVec3<T>& a) {
    using std::sqrt;  // for lane packs, argument-dependent lookup finds the SIMD library's sqrt
    return a * (1.0 / sqrt(dot(a, a)));
}

/// Largest of the three components (the Russian-roulette survival probability of a colour).
constexpr double max_component(const Vec3& a) {
    const double xy = a.x > a.y ? a.x : a.y;
    return xy > a.z ? xy : a.z;
}

/// True when every component is exactly zero, i.e. a path carrying this throughput can add nothing.
constexpr bool is_black(const Vec3& a) { return a.x == 0.0 && a.y == 0.0 && a.z == 0.0; }

}  // namespace pt
