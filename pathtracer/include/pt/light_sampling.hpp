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
/// any path can ever see.
struct Emitter {
    int sphere = -1;                    ///< Index in Scene::spheres.
    std::optional<SphereCap> wall_cap;  ///< Cap of the emitter that lies inside an enclosing wall.
};

/// Every sphere of `scene` with non-zero emission, in scene order.
///
/// Each gets a `wall_cap` when an opaque sphere W (diffuse or specular) encloses the start of the
/// central camera ray (camera.origin + 140 camera.direction, where the camera's rays start) but not
/// the emitter's centre, and the two surfaces meet: the path never leaves W (its surface reflects
/// everything back inside), so only the emitter's surface inside W is ever visible, and that is a
/// cap facing W's centre. Of several such walls the one giving the lowest cap is kept. For
/// smallpt's Cornell box that is the ceiling's: the 0.27 the light pokes below it.
///
/// Assumes, as the wall's opacity does, that every primary ray starts inside every wall the central
/// one starts in (true of smallpt's camera and box).
std::vector<Emitter> find_emitters(const Scene& scene);

/// The cap of `emitter` to sample from shading point `x`; it contains every point of the emitter that
/// `x` can see (and usually some it cannot, which the shadow ray then rejects).
///
/// The wall cap, or the cap facing `x` (the visible cap of a sphere seen from outside, bounded by the
/// tangent cone), whichever is lower; with neither (no wall cap and `x` inside or on the emitter), the
/// whole sphere.
SphereCap cap_to_sample(const Scene& scene, const Emitter& emitter, const Vec3& x);

}  // namespace pt
