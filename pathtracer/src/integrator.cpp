#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include <pt/integrator.hpp>
#include <pt/optics.hpp>
#include <pt/trig.hpp>

#include "path_support.hpp"

namespace pt {
namespace {

/// A path still to be followed: where it goes, what it carries, how many bounces it has made.
struct PathState {
    Ray ray;
    Vec3 throughput;
    int depth;
};

}  // namespace

Vec3 radiance(const Scene& scene, const Ray& camera_ray, PathSampler& sampler) {
    std::uint64_t rays = 0;
    return radiance(scene, camera_ray, sampler, rays);
}

Vec3 radiance(const Scene& scene, const Ray& camera_ray, PathSampler& sampler, std::uint64_t& rays) {
    Vec3 total;
    detail::BranchStack<PathState> pending;
    PathState path{camera_ray, {1.0, 1.0, 1.0}, 0};
    for (;;) {
        // Follow `path` until it escapes, is absorbed or carries nothing; then resume a waiting branch.
        bool alive = true;
        Hit hit;
        while (alive && (++rays, scene.intersect(path.ray, hit))) {
            const Vec3 d = path.ray.direction;
            const Vec3 x = path.ray.at(hit.t);
            const SurfacePoint object = scene.surface_at(hit, x);
            const Vec3 n = object.normal;
            const Vec3 nl = dot(n, d) < 0.0 ? n : -n;
            Vec3 f = object.colour;
            total += path.throughput * object.emission;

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
                    const double u1 = sampler.next();
                    const double u2 = sampler.next();
                    path.ray = {x, detail::sample_cosine_hemisphere(nl, u1, u2)};
                    path.throughput = path.throughput * f;
                    break;
                }
                case Material::specular: {
                    path.ray = {x, reflect(d, n)};
                    path.throughput = path.throughput * f;
                    break;
                }
                case Material::glass: {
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
