#include <cmath>
#include <cstddef>
#include <numbers>

#include <pt/light_sampling.hpp>
#include <pt/trig.hpp>

namespace pt {
namespace {

bool contains(const Sphere& sphere, const Vec3& p) {
    const Vec3 v = p - sphere.center;
    return dot(v, v) <= sphere.radius * sphere.radius;
}

/// `height` grown for safety, but never past the whole sphere.
double grown(double height, double radius) {
    const double h = height * (1.0 + kCapGrowth);
    return h < 2.0 * radius ? h : 2.0 * radius;
}

/// The cap of `emitter` inside `wall`, or nullopt if the two surfaces do not meet. `wall` must not
/// contain the emitter's centre.
std::optional<SphereCap> cap_inside(const Sphere& emitter, const Sphere& wall) {
    const Vec3 to_wall = wall.center - emitter.center;
    const double d = length(to_wall);
    const double re = emitter.radius;
    const double rw = wall.radius;
    // Law of cosines for the circle where the surfaces meet, cos alpha = (Re^2 + D^2 - Rw^2) / (2 Re D),
    // rewritten as Re (1 - cos alpha) = (Rw + Re - D)(Rw + D - Re) / (2 D): the first factor is how
    // deep the emitter dips into the wall, which for the Cornell box's walls of radius 1e5 would
    // otherwise be lost in the cancellation of D^2 - Rw^2.
    const double overlap = rw + re - d;
    const double other = rw + d - re;
    if (!(overlap > 0.0 && other > 0.0)) {
        return std::nullopt;  // the emitter is entirely outside the wall, or the wall inside the emitter
    }
    return SphereCap{emitter.center, re, to_wall * (1.0 / d), grown(overlap * other / (2.0 * d), re)};
}

}  // namespace

double SphereCap::area() const { return 2.0 * std::numbers::pi * radius * height; }

Vec3 sample_cap_point(const SphereCap& cap, double u1, double u2) {
    // 1 - cos alpha is uniform on [0, h/R]; sin alpha from (1 - cos)(1 + cos) keeps its precision
    // near the pole, where 1 - cos^2 would cancel.
    const double one_minus_cos = cap.height * u1 / cap.radius;
    const double cos_alpha = 1.0 - one_minus_cos;
    const double sin_alpha = std::sqrt(one_minus_cos * (2.0 - one_minus_cos));
    const CosSin phi = cos_sin_turns(u2);
    // An orthonormal frame (u, v, w) around the axis, built as smallpt builds its diffuse frame.
    const Vec3& w = cap.axis;
    const Vec3 u = normalize(cross(std::fabs(w.x) > 0.1 ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0}, w));
    const Vec3 v = cross(w, u);
    const Vec3 direction = u * (phi.cos * sin_alpha) + v * (phi.sin * sin_alpha) + w * cos_alpha;
    return cap.center + direction * cap.radius;
}

std::vector<Emitter> find_emitters(const Scene& scene) {
    const Vec3 start = scene.camera.origin + scene.camera.direction * 140.0;
    std::vector<Emitter> emitters;
    for (std::size_t e = 0; e < scene.spheres.size(); ++e) {
        const Sphere& emitter = scene.spheres[e];
        if (is_black(emitter.emission)) {
            continue;
        }
        Emitter found{static_cast<int>(e), std::nullopt, -1};
        for (std::size_t w = 0; w < scene.spheres.size(); ++w) {
            const Sphere& wall = scene.spheres[w];
            // Glass lets paths through, and a wall around the emitter's centre does not cut it down
            // to a cap facing it (nor, around the camera too, hide any of it).
            if (w == e || wall.material == Material::glass || !contains(wall, start) ||
                contains(wall, emitter.center)) {
                continue;
            }
            const std::optional<SphereCap> cap = cap_inside(emitter, wall);
            if (cap && (!found.wall_cap || cap->height < found.wall_cap->height)) {
                found.wall_cap = cap;
                found.wall = static_cast<int>(w);
            }
        }
        emitters.push_back(found);
    }
    return emitters;
}

SphereCap cap_to_sample(const Scene& scene, const Emitter& emitter, const Vec3& x) {
    const Sphere& sphere = scene.spheres[static_cast<std::size_t>(emitter.sphere)];
    const double r = sphere.radius;
    const Vec3 to_x = x - sphere.center;
    const double d2 = dot(to_x, to_x);
    // Outside the wall the emitter may be seen beyond it: the wall cap holds only inside.
    std::optional<SphereCap> cap;
    if (emitter.wall_cap && within_wall(scene.spheres[static_cast<std::size_t>(emitter.wall)], x)) {
        cap = emitter.wall_cap;
    }
    if (const double d = std::sqrt(d2); d > r) {
        // Seen from outside at distance d, the visible part is bounded by the tangent cone, whose
        // circle of contact lies R^2/d from the centre: height R - R^2/d = R (d - R) / d.
        const SphereCap facing{sphere.center, r, to_x * (1.0 / d), grown(r * (d - r) / d, r)};
        if (facing.height > 0.0 && (!cap || facing.height < cap->height)) {
            cap = facing;
        }
    }
    // Inside or on the sphere (or too close to it to tell), all of it may be visible.
    return cap ? *cap : SphereCap{sphere.center, r, {0.0, 0.0, 1.0}, 2.0 * r};
}

}  // namespace pt
