#pragma once
// What the scalar integrators (integrator.cpp, nee_integrator.cpp) and the packet one share: smallpt's
// indices of refraction, the stack of glass branches waiting to be traced, the diffuse bounce and the
// glass one.

#include <array>
#include <cmath>
#include <cstdlib>
#include <optional>

#include <pt/integrator.hpp>
#include <pt/optics.hpp>
#include <pt/ray.hpp>
#include <pt/sampler.hpp>
#include <pt/trig.hpp>
#include <pt/vec3.hpp>

namespace pt::detail {

/// Index of refraction of the air around smallpt's glass.
inline constexpr double kAirIndex = 1.0;
/// Index of refraction of smallpt's glass.
inline constexpr double kGlassIndex = 1.5;

/// Following one branch depth first leaves at most one sibling waiting per bounce at which glass
/// splits, and splits happen only at depths 1..kGlassSplitDepth; the waiting siblings have strictly
/// increasing depths, so this many slots always suffice.
inline constexpr int kMaxPendingBranches = kGlassSplitDepth;

/// A fixed-capacity LIFO of branches (`State`: a ray, what it carries, its depth...) waiting to be
/// traced; never allocates.
template <class State>
class BranchStack {
public:
    /// No branch waits.
    bool empty() const { return _size == 0; }

    /// Saves `state` to be traced after the current branch.
    void push(const State& state) {
        // Kept in release builds too: it costs one compare per glass split and turns a broken bound
        // into a crash instead of a silent overwrite.
        if (_size >= kMaxPendingBranches) {
            std::abort();
        }
        _items[static_cast<std::size_t>(_size++)] = state;
    }

    /// The branch saved last; the stack must not be empty.
    State pop() { return _items[static_cast<std::size_t>(--_size)]; }

private:
    std::array<State, kMaxPendingBranches> _items{};
    int _size = 0;
};

/// A cosine-distributed direction in the hemisphere around unit normal `w` (smallpt's construction),
/// from two uniform numbers in [0, 1).
inline Vec3 sample_cosine_hemisphere(const Vec3& w, double u1, double u2) {
    const CosSin phi = cos_sin_turns(u1);  // the angle 2 pi u1 around w
    const double r2s = std::sqrt(u2);
    const Vec3 u = normalize(cross(std::fabs(w.x) > 0.1 ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0}, w));
    const Vec3 v = cross(w, u);
    return normalize(u * phi.cos * r2s + v * phi.sin * r2s + w * std::sqrt(1.0 - u2));
}

/// smallpt's glass at `x` (incoming direction `d`, outward normal `n`, colour `f` after the roulette):
/// total internal reflection, else up to kGlassSplitDepth both branches (the refracted one waits on
/// `pending`, a copy of `path` with its ray and throughput), beyond it one branch chosen at random,
/// reflection with probability 1/4 + Re/2. Updates `path` to the branch followed now.
template <class State>
void scatter_at_glass(State& path, const Vec3& x, const Vec3& d, const Vec3& n, const Vec3& f,
                      PathSampler& sampler, BranchStack<State>& pending) {
    const Ray reflected{x, reflect(d, n)};
    const std::optional<Refraction> refraction = refract(d, n, kAirIndex, kGlassIndex);
    if (!refraction) {  // total internal reflection
        path.ray = reflected;
        path.throughput = path.throughput * f;
        return;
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
        return;
    }
    // Follow both: refraction waits, reflection goes on now.
    const Vec3 refracted_throughput = path.throughput * f * tr;
    if (!is_black(refracted_throughput)) {
        State branch = path;
        branch.ray = refracted;
        branch.throughput = refracted_throughput;
        pending.push(branch);
    }
    path.ray = reflected;
    path.throughput = path.throughput * f * re;
}

}  // namespace pt::detail
