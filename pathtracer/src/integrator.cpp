#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include <pt/integrator.hpp>
#include <pt/optics.hpp>
#include <pt/trig.hpp>

namespace pt {
namespace {

/// A path still to be followed: where it goes, what it carries, how many bounces it has made.
struct PathState {
    Ray ray;
    Vec3 throughput;
    int depth;
};

// Index of refraction of smallpt's glass and of the air around it.
constexpr double kAirIndex = 1.0;
constexpr double kGlassIndex = 1.5;

// Following one branch depth first leaves at most one sibling waiting per bounce at which glass
// splits, and splits happen only at depths 1..kGlassSplitDepth; the waiting siblings have strictly
// increasing depths, so this many slots always suffice.
constexpr int kMaxPendingBranches = kGlassSplitDepth;

/// A fixed-capacity LIFO of branches waiting to be traced; never allocates.
class BranchStack {
public:
    bool empty() const { return _size == 0; }
    void push(const PathState& state) {
        // Kept in release builds too: it costs one compare per glass split and turns a broken bound
        // into a crash instead of a silent overwrite.
        if (_size >= kMaxPendingBranches) {
            std::abort();
        }
        _items[static_cast<std::size_t>(_size++)] = state;
    }
    PathState pop() { return _items[static_cast<std::size_t>(--_size)]; }

private:
    std::array<PathState, kMaxPendingBranches> _items{};
    int _size = 0;
};

/// A cosine-distributed direction in the hemisphere around unit normal `w` (smallpt's construction).
Vec3 sample_cosine_hemisphere(const Vec3& w, double u1, double u2) {
    const CosSin phi = cos_sin_turns(u1);  // the angle 2 pi u1 around w
    const double r2s = std::sqrt(u2);
    const Vec3 u = normalize(cross(std::fabs(w.x) > 0.1 ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0}, w));
    const Vec3 v = cross(w, u);
    return normalize(u * phi.cos * r2s + v * phi.sin * r2s + w * std::sqrt(1.0 - u2));
}

}  // namespace

Vec3 radiance(const Scene& scene, const Ray& camera_ray, PathSampler& sampler) {
    std::uint64_t rays = 0;
    return radiance(scene, camera_ray, sampler, rays);
}

Vec3 radiance(const Scene& scene, const Ray& camera_ray, PathSampler& sampler, std::uint64_t& rays) {
    Vec3 total;
    BranchStack pending;
    PathState path{camera_ray, {1.0, 1.0, 1.0}, 0};
    for (;;) {
        // Follow `path` until it escapes, is absorbed or carries nothing; then resume a waiting branch.
        bool alive = true;
        Hit hit;
        while (alive && (++rays, scene.intersect(path.ray, hit))) {
            const Sphere& object = scene.spheres[static_cast<std::size_t>(hit.index)];
            const Vec3 d = path.ray.direction;
            const Vec3 x = path.ray.at(hit.t);
            const Vec3 n = normalize(x - object.center);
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
                    path.ray = {x, sample_cosine_hemisphere(nl, u1, u2)};
                    path.throughput = path.throughput * f;
                    break;
                }
                case Material::specular: {
                    path.ray = {x, reflect(d, n)};
                    path.throughput = path.throughput * f;
                    break;
                }
                case Material::glass: {
                    const Ray reflected{x, reflect(d, n)};
                    const std::optional<Refraction> refraction = refract(d, n, kAirIndex, kGlassIndex);
                    if (!refraction) {  // total internal reflection
                        path.ray = reflected;
                        path.throughput = path.throughput * f;
                        break;
                    }
                    const double re = refraction->reflectance;
                    const double tr = 1.0 - re;
                    const Ray refracted{x, refraction->direction};
                    if (path.depth > kGlassSplitDepth) {
                        // Choose one branch, reflection with probability P = 1/4 + Re/2.
                        const double p = 0.25 + 0.5 * re;
                        if (sampler.next() < p) {
                            path.ray = reflected;
                            path.throughput = path.throughput * f * (re / p);
                        } else {
                            path.ray = refracted;
                            path.throughput = path.throughput * f * (tr / (1.0 - p));
                        }
                    } else {
                        // Follow both: refraction waits, reflection goes on now.
                        const Vec3 refracted_throughput = path.throughput * f * tr;
                        if (!is_black(refracted_throughput)) {
                            pending.push({refracted, refracted_throughput, path.depth});
                        }
                        path.ray = reflected;
                        path.throughput = path.throughput * f * re;
                    }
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
