#pragma once

#include <cmath>

#include <pt/ray.hpp>
#include <pt/sphere.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// A flat triangle with its colour and material. Meshes are lists of these (obj_mesh.hpp); many of
/// them go under a bounding volume hierarchy (bvh.hpp).
///
/// Its outward side is the one from which v0, v1, v2 are seen counter-clockwise (`normal` points
/// there, as in OBJ files and pbrt): it matters only for glass, which refracts into the inward side.
/// Triangles do not emit light (only spheres do; see docs/SCENES.md).
struct Triangle {
    Vec3 v0;                                ///< First vertex.
    Vec3 edge1;                             ///< v1 - v0.
    Vec3 edge2;                             ///< v2 - v0.
    Vec3 normal;                            ///< Unit geometric normal, normalize(edge1 x edge2).
    Vec3 colour;                            ///< Reflectance/transmittance per RGB component, in [0, 1].
    Material material = Material::diffuse;  ///< Scattering model.

    /// Distance along `ray` to the hit farther than kIntersectEpsilon, or 0 for a miss.
    ///
    /// The Moller-Trumbore test (T. Moller, B. Trumbore, "Fast, Minimum Storage Ray-Triangle
    /// Intersection", Journal of Graphics Tools 2(1), 1997): solves o + t d = v0 + u e1 + v e2 by
    /// Cramer's rule with the triple products written as dot and cross products. Edges and vertices
    /// count as inside (u, v >= 0, u + v <= 1), so a ray through an edge shared by two triangles hits
    /// both at the same distance and the scene's tie rule picks one. A ray parallel to the plane
    /// (determinant exactly 0), including one in the plane, misses; both faces are hit.
    double intersect(const Ray& ray) const {
        const Vec3 p = cross(ray.direction, edge2);
        const double det = dot(edge1, p);
        if (det == 0.0) {
            return 0.0;
        }
        const double inv_det = 1.0 / det;
        const Vec3 s = ray.origin - v0;
        const double u = dot(s, p) * inv_det;
        if (!(u >= 0.0 && u <= 1.0)) {
            return 0.0;
        }
        const Vec3 q = cross(s, edge1);
        const double v = dot(ray.direction, q) * inv_det;
        if (!(v >= 0.0 && u + v <= 1.0)) {
            return 0.0;
        }
        const double t = dot(edge2, q) * inv_det;
        return t > kIntersectEpsilon ? t : 0.0;
    }
};

/// The triangle (a, b, c) with `colour` and `material`; its normal is normalize((b - a) x (c - a)).
/// The triangle must not be degenerate (see triangle_is_degenerate()).
inline Triangle make_triangle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& colour,
                              Material material) {
    const Vec3 e1 = b - a;
    const Vec3 e2 = c - a;
    return {a, e1, e2, normalize(cross(e1, e2)), colour, material};
}

/// Whether (a, b, c) has (almost) no area: twice its area is at most 1e-12 times the square of its
/// longest edge, so its normal would be meaningless (two equal vertices, or three on a line).
inline bool triangle_is_degenerate(const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = cross(b - a, c - a);
    const double longest2 = std::fmax(dot(b - a, b - a), std::fmax(dot(c - a, c - a), dot(c - b, c - b)));
    return !(std::sqrt(dot(n, n)) > 1e-12 * longest2);
}

}  // namespace pt
