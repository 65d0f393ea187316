#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <numbers>
#include <optional>

#include <pt/integrator.hpp>
#include <pt/nee_integrator.hpp>
#include <pt/optics.hpp>
#include <pt/trig.hpp>

#include "path_support.hpp"

// The path-following skeleton (PathState, the branch stack, the diffuse frame, the glass split) mirrors
// integrator.cpp's radiance() step for step, so that the two estimators differ only where NEE does.

namespace pt {
namespace {

/// A path still to be followed: where it goes, what it carries, how many bounces it has made, and
/// whether the emission it meets next is still its to count.
struct PathState {
    Ray ray;
    Vec3 throughput;
    int depth;
    bool count_emission;  // false after a diffuse bounce: NEE at that vertex counted the light already
    int from_diffuse;     // the sphere of the diffuse vertex the ray leaves (NEE skipped it), or -1 (none,
                          // or the vertex is not on a sphere)
};

/// Whether a ray that left the diffuse vertex on sphere `from_diffuse` must ignore the emission of
/// sphere `index`, because NEE at that vertex sampled it.
bool sampled_by_nee(std::span<const Emitter> emitters, int index, int from_diffuse) {
    return index != from_diffuse &&
           std::any_of(emitters.begin(), emitters.end(), [&](const Emitter& e) { return e.sphere == index; });
}

/// Light arriving at diffuse point `x` (normal `nl` facing the incoming ray, on sphere `shaded`)
/// straight from the emitters, one area sample of each, times `weight` (throughput times the
/// surface colour, already reweighted by the roulette).
///
/// The estimator of the reflected radiance for one emitter with uniform-by-area samples y on a cap
/// of area A is (f / pi) Le cos_x cos_y A / |y - x|^2 (PBRT 3rd ed., section 14.2, "Sampling Light
/// Sources"), with cos_y taken as |cos_y| because smallpt's lights emit from both sides.
Vec3 direct_light(const Scene& scene, std::span<const Emitter> emitters, int shaded, const Vec3& x,
                  const Vec3& nl, const Vec3& weight, PathSampler& sampler, std::uint64_t& rays) {
    Vec3 sum;
    for (const Emitter& emitter : emitters) {
        // Both numbers are drawn before any test: a fixed count per vertex, whatever is rejected.
        const double u1 = sampler.next();
        const double u2 = sampler.next();
        if (emitter.sphere == shaded) {
            continue;
        }
        const SphereCap cap = cap_to_sample(scene, emitter, x);
        const Vec3 y = sample_cap_point(cap, u1, u2);
        const Vec3 to_y = y - x;
        const double dist2 = dot(to_y, to_y);
        // A point nearer than the intersection tolerance could never be hit by a shadow ray (nor by a
        // bounced one); skipping it also keeps 1 / dist^2 finite.
        if (!(dist2 > kIntersectEpsilon * kIntersectEpsilon)) {
            continue;
        }
        const double dist = std::sqrt(dist2);
        const Vec3 w = to_y * (1.0 / dist);
        const double cos_x = dot(nl, w);
        // Below the surface: a ray leaving a wall's inner surface outwards would not even see the
        // wall (the hit at t ~ 0 is ignored), so it must not be cast.
        if (!(cos_x > 0.0)) {
            continue;
        }
        // The sampled point must be the first thing hit: not hidden by another object, and not on
        // the far side of the emitter itself (caps include points x cannot see).
        Hit hit;
        ++rays;
        if (!scene.intersect({x, w}, hit) || hit.kind != Shape::sphere || hit.index != emitter.sphere ||
            !(std::fabs(hit.t - dist) <= 1e-6 * dist + 1e-4)) {
            continue;
        }
        const Sphere& light = scene.spheres[static_cast<std::size_t>(emitter.sphere)];
        const double cos_y = std::fabs(dot(normalize(y - light.center), w));
        sum += weight * light.emission * (cos_x * cos_y * cap.area() / (std::numbers::pi * dist2));
    }
    return sum;
}

}  // namespace

Vec3 radiance_nee(const Scene& scene, std::span<const Emitter> emitters, const Ray& camera_ray,
                  PathSampler& sampler, std::uint64_t& rays) {
    const auto trace = [&](const Ray& ray, Hit& hit) {
        ++rays;
        return scene.intersect(ray, hit);
    };
    Vec3 total;
    detail::BranchStack<PathState> pending;
    PathState path{camera_ray, {1.0, 1.0, 1.0}, 0, true, -1};
    for (;;) {
        // Follow `path` until it escapes, is absorbed or carries nothing; then resume a waiting branch.
        bool alive = true;
        Hit hit;
        while (alive && trace(path.ray, hit)) {
            const Vec3 d = path.ray.direction;
            const Vec3 x = path.ray.at(hit.t);
            const SurfacePoint object = scene.surface_at(hit, x);
            const Vec3 n = object.normal;
            const Vec3 nl = dot(n, d) < 0.0 ? n : -n;
            Vec3 f = object.colour;
            if (!is_black(object.emission) &&
                (path.count_emission || !sampled_by_nee(emitters, hit.index, path.from_diffuse))) {
                total += path.throughput * object.emission;
            }

            // Russian roulette: survive with probability max(f), reweighted to stay unbiased.
            if (++path.depth > kRouletteDepth) {
                const double p = max_component(f);
                if (sampler.next() < p) {
                    f = f * (1.0 / p);
                } else {
                    break;
                }
            }

            // A black surface (the light, the front wall) ends the path before any more numbers are drawn.
            if (is_black(path.throughput * f)) {
                break;
            }

            switch (object.material) {
                case Material::diffuse: {
                    // Only spheres emit, so only a vertex on a sphere can be on the emitter it samples.
                    const int on_sphere = hit.kind == Shape::sphere ? hit.index : -1;
                    total +=
                        direct_light(scene, emitters, on_sphere, x, nl, path.throughput * f, sampler, rays);
                    const double u1 = sampler.next();
                    const double u2 = sampler.next();
                    path.ray = {x, detail::sample_cosine_hemisphere(nl, u1, u2)};
                    path.throughput = path.throughput * f;
                    path.count_emission = false;
                    path.from_diffuse = on_sphere;
                    break;
                }
                case Material::specular: {
                    path.ray = {x, reflect(d, n)};
                    path.throughput = path.throughput * f;
                    path.count_emission = true;
                    path.from_diffuse = -1;
                    break;
                }
                case Material::glass: {
                    path.count_emission = true;
                    path.from_diffuse = -1;
                    detail::scatter_at_glass(path, x, d, n, f, sampler, pending);
                    break;
                }
            }
            alive = !is_black(path.throughput);
        }
        if (pending.empty()) {
            return total;
        }
        path = pending.pop();
    }
}

}  // namespace pt
