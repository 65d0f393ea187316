#pragma once

#include <optional>
#include <vector>

#include <pt/scene.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// The relative amount by which every cap is grown, so that rounding never cuts off a visible sliver
/// (the cap's area grows with it, so the estimate stays unbiased).
inline constexpr double kCapGrowth = 1e-6;

/// The part of a sphere's surface within angle alpha_max of `axis`, seen from the centre: a "polar
/// cap" of height `height` measured along the axis from the pole.
struct SphereCap {
    Vec3 center;          ///< Centre of the sphere the cap lies on.
    double radius = 0.0;  ///< Radius of that sphere.
    Vec3 axis;            ///< Unit vector from the centre towards the cap's pole.
    double height = 0.0;  ///< Height along the axis, 0 < height <= 2 * radius (2 * radius: the whole sphere).

    /// Surface area, 2 pi R h (Archimedes' hat-box theorem: a sphere's area between two parallel
    /// planes depends only on their distance, as for the circumscribed cylinder).
    double area() const;
};

/// A point on `cap` distributed uniformly by area, from two uniform numbers in [0, 1); its pdf with
/// respect to area is 1 / cap.area().
///
/// Because area is linear in height (hat-box theorem), cos alpha = 1 - h u1 / R is uniform on
/// [1 - h/R, 1], and the azimuth is phi = 2 pi u2: uniform sampling of the cone of directions from
/// the centre (P. Shirley, C. Wang, K. Zimmerman, "Monte Carlo Techniques for Direct Lighting
/// Calculations", ACM TOG 15(1), 1996; PBRT 3rd ed., section 13.6.4, "Sampling a Cone"). Uses only
/// + - * / sqrt, and cos_sin_turns for the azimuth.
Vec3 sample_cap_point(const SphereCap& cap, double u1, double u2);

/// A light source: an emitting sphere and, if the geometry allows it, the only part of its surface
/// a point inside an enclosing wall can ever see.
struct Emitter {
    int sphere = -1;                    ///< Index in Scene::spheres.
    std::optional<SphereCap> wall_cap;  ///< Cap of the emitter that lies inside the wall `wall`.
    int wall = -1;                      ///< Index in Scene::spheres of that wall, or -1 without a wall cap.
};

/// How far outside a wall's surface a point still counts as inside it: the intersection tolerance,
/// so that a point computed on the wall's inner surface (off it by rounding) is inside.
inline constexpr double kWallTolerance = kIntersectEpsilon;

/// Whether `x` lies inside `wall` or within kWallTolerance outside its surface.
inline bool within_wall(const Sphere& wall, const Vec3& x) {
    const Vec3 v = x - wall.center;
    const double reach = wall.radius + kWallTolerance;
    return dot(v, v) <= reach * reach;
}

/// Every sphere of `scene` with non-zero emission, in scene order.
///
/// Each gets a `wall_cap` when an opaque sphere W (diffuse or specular) encloses the start of the
/// central camera ray (camera.origin + 140 camera.direction, where the camera's rays start) but not
/// the emitter's centre, and the two surfaces meet: from a point inside W nothing outside W can be
/// seen (W's surface reflects everything back inside), so only the emitter's surface inside W is
/// visible there, and that is a cap facing W's centre. Of several such walls the one giving the
/// lowest cap is kept. For smallpt's Cornell box that is the ceiling's: the 0.27 the light pokes
/// below it. The camera ray only chooses the wall: cap_to_sample() uses the wall cap only at points
/// inside W, so a path that starts outside W (another camera can start some there) is still right.
std::vector<Emitter> find_emitters(const Scene& scene);

/// The cap of `emitter` to sample from shading point `x`; it contains every point of the emitter that
/// `x` can see (and usually some it cannot, which the shadow ray then rejects).
///
/// The wall cap if `x` is within_wall() of the emitter's wall, or the cap facing `x` (the visible cap
/// of a sphere seen from outside, bounded by the tangent cone), whichever is lower; with neither (no
/// wall cap for `x` and `x` inside or on the emitter), the whole sphere.
SphereCap cap_to_sample(const Scene& scene, const Emitter& emitter, const Vec3& x);

}  // namespace pt
