#pragma once

#include <cmath>
#include <utility>

#include <pt/ray.hpp>
#include <pt/sphere.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// Which part of a capped cylinder a ray hit.
enum class CylinderPart {
    side,  ///< The curved side.
    base,  ///< The disc at `base`, whose outward normal is -axis.
    top,   ///< The disc at base + height * axis, whose outward normal is +axis.
};

/// Where along a ray it meets a cylinder, and on which part.
struct CylinderHit {
    double t = 0.0;                          ///< Distance along the ray, or 0 for a miss.
    CylinderPart part = CylinderPart::side;  ///< The part hit.
};

/// A closed (capped) circular cylinder with its colour and material: the points within `radius` of
/// the segment from `base` to base + height * axis. Cylinders do not emit light (only spheres do).
struct Cylinder {
    Vec3 base;                              ///< Centre of the base disc.
    Vec3 axis;                              ///< Unit vector from the base to the top.
    double height = 0.0;                    ///< Distance between the two discs, above 0.
    double radius = 0.0;                    ///< Radius, above 0.
    Vec3 colour;                            ///< Reflectance/transmittance per RGB component, in [0, 1].
    Material material = Material::diffuse;  ///< Scattering model.

    /// The nearest hit farther than kIntersectEpsilon along `ray` (t = 0: a miss).
    ///
    /// The side is the quadric |w_perp + t d_perp|^2 = r^2, with w = o - base and the parts
    /// perpendicular to the axis (the ray-cylinder quadratic of the ray-tracing texts, e.g. pbrt 3rd
    /// ed., section 3.2.2, in world coordinates), whose roots count where 0 <= axial position <=
    /// height; each cap is a plane hit whose point lies within the radius. Of the up to four
    /// candidates the nearest beyond the epsilon wins, so a ray from inside finds the wall or cap it
    /// leaves by. Boundaries count as inside (a tangent ray grazes the side; on the rim the side,
    /// tested first, wins a tie). A ray parallel to the axis has no side hit, only caps.
    CylinderHit intersect(const Ray& ray) const {
        const Vec3 w = ray.origin - base;
        const double w_axial = dot(w, axis);
        const double d_axial = dot(ray.direction, axis);
        const Vec3 w_perp = w - axis * w_axial;
        const Vec3 d_perp = ray.direction - axis * d_axial;
        const double r2 = radius * radius;
        CylinderHit best;
        const auto offer = [&best](double t, CylinderPart part) {
            if (t > kIntersectEpsilon && (best.t == 0.0 || t < best.t)) {
                best = {t, part};
            }
        };
        // The side: a t^2 + 2 b t + c = 0.
        const double a = dot(d_perp, d_perp);
        if (a > 0.0) {
            const double b = dot(w_perp, d_perp);
            const double c = dot(w_perp, w_perp) - r2;
            const double disc = b * b - a * c;
            if (disc >= 0.0) {
                const double root = std::sqrt(disc);
                for (const double t : {(-b - root) / a, (-b + root) / a}) {
                    const double s = w_axial + t * d_axial;
                    if (s >= 0.0 && s <= height) {
                        offer(t, CylinderPart::side);
                    }
                }
            }
        }
        // The caps: the planes at axial positions 0 and height.
        if (d_axial != 0.0) {
            for (const auto& [s, part] :
                 {std::pair{0.0, CylinderPart::base}, std::pair{height, CylinderPart::top}}) {
                const double t = (s - w_axial) / d_axial;
                const Vec3 p = w_perp + d_perp * t;
                if (dot(p, p) <= r2) {
                    offer(t, part);
                }
            }
        }
        return best;
    }

    /// The outward unit normal at `x`, a point of `part`.
    Vec3 normal_at(const Vec3& x, CylinderPart part) const {
        switch (part) {
            case CylinderPart::base:
                return -axis;
            case CylinderPart::top:
                return axis;
            case CylinderPart::side:
                break;
        }
        const Vec3 w = x - base;
        return normalize(w - axis * dot(w, axis));
    }
};

}  // namespace pt
