// The packet integrator: smallpt's estimator and its explicit-light-sampling variant (integrator.cpp
// and nee_integrator.cpp are the scalar references) on kLaneCount paths at once. One bounce of one path is
// PacketTracer::bounce(); everything else here is bookkeeping that keeps every lane busy and the result
// independent of the order lanes finish in.

#include <algorithm>
#include <array>
#include <cstdlib>
#include <numbers>
#include <vector>

#include <pt/error.hpp>
#include <pt/integrator.hpp>
#include <pt/lane_sampler.hpp>
#include <pt/lanes.hpp>
#include <pt/light_sampling.hpp>
#include <pt/nee_integrator.hpp>
#include <pt/packet_integrator.hpp>
#include <pt/trig.hpp>

#include "path_support.hpp"

namespace pt {
namespace {

using detail::kAirIndex;
using detail::kGlassIndex;

/// The spheres as arrays of their parameters, so that one sphere's values broadcast to all lanes and
/// a lane's hit sphere is one indexed load per parameter.
struct SphereTable {
    SphereTable(const Scene& scene, std::span<const Emitter> emitters) : count(scene.spheres.size()) {
        for (const Sphere& s : scene.spheres) {
            center.push_back(s.center);
            radius.push_back(s.radius);
            emission.push_back(s.emission);
            colour.push_back(s.colour);
            material.push_back(static_cast<double>(s.material));
            emits.push_back(is_black(s.emission) ? 0.0 : 1.0);
            sampled.push_back(0.0);
        }
        for (const Emitter& e : emitters) {
            sampled[static_cast<std::size_t>(e.sphere)] = 1.0;
        }
    }
    std::size_t count;
    std::vector<Vec3> center;
    std::vector<double> radius;
    std::vector<Vec3> emission;
    std::vector<Vec3> colour;
    std::vector<double> material;  // Material as a number, for lane-wise comparison
    std::vector<double> emits;     // 1 for a sphere with non-zero emission
    std::vector<double> sampled;   // 1 for a sphere that explicit light sampling samples (an Emitter)
};

/// Per lane, an index into the sphere table.
using LaneIndex = std::array<std::size_t, kLaneCount>;

LaneIndex to_indices(const Lanes& index) {
    const LaneU64 i = to_u64_exact(index);
    LaneIndex result{};
    for (std::size_t l = 0; l < kLaneCount; ++l) {
        result[l] = static_cast<std::size_t>(i[l]);
    }
    return result;
}

/// The vector of `table[index[l]]` over lanes l.
Lanes gather(const std::vector<double>& table, const LaneIndex& index) {
    return Lanes([&](auto l) { return table[index[l]]; });
}

LaneVec3 gather(const std::vector<Vec3>& table, const LaneIndex& index) {
    return {Lanes([&](auto l) { return table[index[l]].x; }),
            Lanes([&](auto l) { return table[index[l]].y; }),
            Lanes([&](auto l) { return table[index[l]].z; })};
}

LaneVec3 broadcast(const Vec3& v) { return {v.x, v.y, v.z}; }

/// Scene::intersect() on every lane: the same tests in the same order (last sphere first, a hit
/// replaces the nearest one only if strictly nearer), without branches.
LaneMask intersect(const SphereTable& spheres, const LaneVec3& origin, const LaneVec3& direction,
                   Lanes& nearest, Lanes& index) {
    nearest = Scene::kFarAway;
    index = -1.0;
    for (std::size_t i = spheres.count; i-- > 0;) {
        // Sphere::intersect()'s formula; where det < 0 the square root is NaN, and NaN fails every
        // comparison below, as the scalar code's early "miss" return would.
        const LaneVec3 op = broadcast(spheres.center[i]) - origin;
        const Lanes b = dot(op, direction);
        const double r = spheres.radius[i];
        const Lanes det = b * b - dot(op, op) + r * r;
        const Lanes root = stdx::sqrt(det);
        const Lanes near_t = b - root;
        const Lanes far_t = b + root;
        const Lanes t =
            select(near_t > kIntersectEpsilon, near_t, select(far_t > kIntersectEpsilon, far_t, 0.0));
        const LaneMask closer = det >= 0.0 && t != 0.0 && t < nearest;
        stdx::where(closer, nearest) = t;
        stdx::where(closer, index) = static_cast<double>(i);
    }
    return nearest < Scene::kFarAway;
}

/// cos_sin_turns() per lane: the nearest quarter turn (floor of u * 4 + 1/2, exact), the shared
/// polynomials, then the quadrant's rotation.
void cos_sin_turns(const Lanes& u, Lanes& cos_phi, Lanes& sin_phi) {
    const Lanes quarters = u * 4.0;
    const Lanes quadrant = floor_nonnegative(quarters + 0.5);
    Lanes s = 0.0;
    Lanes c = 0.0;
    sin_cos_taylor(Lanes((quarters - quadrant) * kQuarterTurn), s, c);
    const LaneMask q1 = quadrant == 1.0;
    const LaneMask q2 = quadrant == 2.0;
    const LaneMask q3 = quadrant == 3.0;
    cos_phi = select(q1, -s, select(q2, -c, select(q3, s, c)));
    sin_phi = select(q1, c, select(q2, -s, select(q3, -c, s)));
}

/// The axis smallpt crosses with unit `w` to start a frame around it, per lane: y where w has a
/// sizeable x component, else x (w is then nearly perpendicular to x): `fabs(w.x) > 0.1 ? (0,1,0) : (1,0,0)`.
LaneVec3 frame_seed(const LaneVec3& w) {
    const LaneMask steep = stdx::abs(w.x) > 0.1;
    return {select(steep, 0.0, 1.0), select(steep, 1.0, 0.0), 0.0};
}

/// The lane form of sample_cosine_hemisphere() in integrator.cpp.
LaneVec3 sample_cosine_hemisphere(const LaneVec3& w, const Lanes& u1, const Lanes& u2) {
    Lanes cos_phi;
    Lanes sin_phi;
    cos_sin_turns(u1, cos_phi, sin_phi);
    const Lanes r2s = stdx::sqrt(u2);
    const LaneVec3 u = normalize(cross(frame_seed(w), w));
    const LaneVec3 v = cross(w, u);
    return normalize(u * cos_phi * r2s + v * sin_phi * r2s + w * stdx::sqrt(1.0 - u2));
}

/// The caps light_sampling.cpp's cap_to_sample() picks, one per lane: all on one emitter's sphere.
struct LaneCap {
    LaneVec3 axis;
    Lanes height;
};

/// cap_to_sample(scene, emitter, x) per lane, with its operations: the wall cap in lanes within the
/// wall, or the cap facing x where that is lower, or the whole sphere.
LaneCap cap_to_sample(const Scene& scene, const Sphere& sphere, const Emitter& emitter, const LaneVec3& x) {
    const double r = sphere.radius;
    const LaneVec3 to_x = x - broadcast(sphere.center);
    const Lanes d = stdx::sqrt(dot(to_x, to_x));
    const Lanes grown = (r * (d - r) / d) * (1.0 + kCapGrowth);
    const Lanes facing_height = select(grown < 2.0 * r, grown, Lanes(2.0 * r));
    LaneMask facing = d > r && facing_height > 0.0;
    LaneCap cap{{0.0, 0.0, 1.0}, 2.0 * r};  // the whole sphere
    if (emitter.wall_cap) {
        // within_wall() per lane; lanes outside the wall keep the whole sphere.
        const Sphere& wall = scene.spheres[static_cast<std::size_t>(emitter.wall)];
        const LaneVec3 v = x - broadcast(wall.center);
        const double reach = wall.radius + kWallTolerance;
        const LaneMask inside = dot(v, v) <= reach * reach;
        facing = facing && (!inside || facing_height < emitter.wall_cap->height);
        cap = {select(inside, broadcast(emitter.wall_cap->axis), cap.axis),
               select(inside, Lanes(emitter.wall_cap->height), cap.height)};
    }
    return {select(facing, to_x * (1.0 / d), cap.axis), select(facing, facing_height, cap.height)};
}

/// sample_cap_point() per lane: uniform by area on each lane's cap of `sphere`.
LaneVec3 sample_cap_point(const Sphere& sphere, const LaneCap& cap, const Lanes& u1, const Lanes& u2) {
    const Lanes one_minus_cos = cap.height * u1 / sphere.radius;
    const Lanes cos_alpha = 1.0 - one_minus_cos;
    const Lanes sin_alpha = stdx::sqrt(one_minus_cos * (2.0 - one_minus_cos));
    Lanes cos_phi;
    Lanes sin_phi;
    cos_sin_turns(u2, cos_phi, sin_phi);
    const LaneVec3& w = cap.axis;
    const LaneVec3 u = normalize(cross(frame_seed(w), w));
    const LaneVec3 v = cross(w, u);
    const LaneVec3 direction = u * (cos_phi * sin_alpha) + v * (sin_phi * sin_alpha) + w * cos_alpha;
    return broadcast(sphere.center) + direction * sphere.radius;
}

/// Where a lane's finished samples wait until every earlier sample is done, so that each sub-pixel
/// sums its samples in sample order exactly as render_pixel() in render.cpp does.
class OrderedSums {
public:
    /// Sums into `out`; lanes may run up to `window` (>= 1) samples ahead of the oldest unfinished one.
    OrderedSums(std::span<Vec3> out, int samples_per_subpixel, std::size_t window)
        : _out(out), _samples(samples_per_subpixel), _weight(1.0 / samples_per_subpixel), _slots(window) {}

    /// Samples the lanes may start: they stay within a window of the oldest unfinished one.
    std::size_t limit() const { return _next + _slots.size(); }

    /// Records the radiance of sample `index`, then sums every sample now complete in order.
    void finish(std::size_t index, const Vec3& radiance) {
        Slot& slot = _slots[index % _slots.size()];
        slot.radiance = radiance;
        slot.done = true;
        for (Slot* next = &_slots[_next % _slots.size()]; next->done; next = &_slots[_next % _slots.size()]) {
            next->done = false;
            add(next->radiance);
            ++_next;
        }
    }

private:
    struct Slot {
        Vec3 radiance;
        bool done = false;
    };

    void add(const Vec3& radiance) {
        _sum += radiance * _weight;
        if (++_sample < _samples) {
            return;
        }
        // Clamping each sub-pixel before averaging is smallpt's (biased but bounded) choice.
        _pixel += Vec3{clamp01(_sum.x), clamp01(_sum.y), clamp01(_sum.z)} * 0.25;
        _sum = {};
        _sample = 0;
        if (++_subpixel < 4) {
            return;
        }
        _out[_pixel_index++] = _pixel;
        _pixel = {};
        _subpixel = 0;
    }

    static double clamp01(double v) { return v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v; }

    std::span<Vec3> _out;
    int _samples;
    double _weight;
    std::vector<Slot> _slots;  // one per sample of the window, by sample index modulo its size
    std::size_t _next = 0;     // the oldest sample not yet summed
    Vec3 _sum;
    Vec3 _pixel;
    int _sample = 0;
    int _subpixel = 0;
    std::size_t _pixel_index = 0;
};

/// A branch waiting in one lane: the scalar integrator's PathState.
struct PendingBranch {
    Ray ray;
    Vec3 throughput;
    double depth = 0.0;
    bool count_emission = true;  // explicit light sampling only: see radiance_nee()
    double from_diffuse = -1.0;
};

/// Follows kLaneCount camera samples at once; a lane whose sample is done takes the next one.
class PacketTracer {
public:
    PacketTracer(const Scene& scene, const Camera& camera, Integrator integrator, int camera_y, int first_x,
                 int samples_per_subpixel, std::span<Vec3> out, std::size_t window, std::uint32_t frame)
        : _scene(scene),
          _nee(integrator == Integrator::nee),
          _has_shapes(!scene.cylinders.empty() || !scene.triangles.empty()),
          _emitters(_nee ? find_emitters(scene) : std::vector<Emitter>{}),
          _spheres(scene, _emitters),
          _camera(camera),
          _camera_y(camera_y),
          _first_x(first_x),
          _samples(samples_per_subpixel),
          _sample_count(out.size() * 4 * static_cast<std::size_t>(samples_per_subpixel)),
          _sums(out, samples_per_subpixel, window),
          _frame(frame) {}

    void run(RenderCounts& counts) {
        prepare_primary_rays(0);
        for (std::size_t l = 0; l < kLaneCount; ++l) {
            start_next_sample(l);
        }
        while (stdx::any_of(_active)) {
            counts.rays += static_cast<std::uint64_t>(stdx::popcount(_active));
            const LaneMask ended = bounce(counts.rays);
            for (std::size_t l = 0; l < kLaneCount; ++l) {
                if (ended[l]) {
                    end_branch(l);
                }
            }
        }
        counts.samples += _sample_count;
    }

private:
    /// One bounce of the path in every active lane: radiance()'s loop body, with masks for branches.
    /// Returns the lanes whose current branch ended (escaped, absorbed or carrying nothing).
    [[gnu::flatten]] LaneMask bounce(std::uint64_t& rays) {
        Lanes t;
        Lanes id;
        LaneMask hit = intersect(_spheres, _origin, _direction, t, id) && _active;
        // Lanes whose nearest hit is a cylinder or a triangle (id -1 there): found lane by lane by the
        // scalar code after the spheres, exactly as Scene::intersect() goes on after its sphere loop.
        LaneMask shape(false);
        std::array<Hit, kLaneCount> shape_hit{};
        if (_has_shapes) {
            for (std::size_t l = 0; l < kLaneCount; ++l) {
                if (!_active[l]) {
                    continue;
                }
                Hit h{t[l], hit[l] ? static_cast<int>(id[l]) : -1, Shape::sphere, CylinderPart::side};
                _scene.intersect_shapes({lane(_origin, l), lane(_direction, l)}, h);
                if (h.kind != Shape::sphere) {
                    shape[l] = true;
                    shape_hit[l] = h;
                    t[l] = h.t;
                    id[l] = -1.0;
                }
            }
            hit = hit || shape;
        }
        const LaneIndex safe_id =
            to_indices(select(hit && !shape, id, 0.0));  // other lanes read sphere 0, and ignore it
        const LaneVec3 d = _direction;
        const LaneVec3 x = _origin + d * t;
        LaneVec3 n = normalize(x - gather(_spheres.center, safe_id));
        LaneVec3 f = gather(_spheres.colour, safe_id);
        Lanes material = gather(_spheres.material, safe_id);
        if (stdx::any_of(shape)) {
            for (std::size_t l = 0; l < kLaneCount; ++l) {
                if (shape[l]) {
                    const SurfacePoint surface = _scene.surface_at(shape_hit[l], lane(x, l));
                    set_lane(n, l, surface.normal);
                    set_lane(f, l, surface.colour);
                    material[l] = static_cast<double>(surface.material);
                }
            }
        }
        const LaneVec3 nl = select(dot(n, d) < 0.0, n, -n);
        const LaneVec3 emitted = _total + _throughput * gather(_spheres.emission, safe_id);
        // Only spheres emit; radiance() adds a shape's zero emission, which changes no bit.
        LaneMask count_emission = hit && !shape;
        if (_nee) {
            // radiance_nee(): light already sampled at the diffuse vertex the ray left is not counted again.
            const Lanes hit_id = select(hit, id, -2.0);
            const LaneMask sampled = gather(_spheres.sampled, safe_id) == 1.0 && hit_id != _from_diffuse;
            count_emission =
                count_emission && gather(_spheres.emits, safe_id) == 1.0 && (_count_emission || !sampled);
        }
        _total = select(count_emission, emitted, _total);

        // Russian roulette: survive with probability max(f), reweighted to stay unbiased.
        stdx::where(hit, _depth) = _depth + 1.0;
        const LaneMask roulette = hit && _depth > static_cast<double>(kRouletteDepth);
        LaneMask go_on = hit;
        if (stdx::any_of(roulette)) {
            const Lanes p = max_component(f);
            const LaneMask survive = _sampler.next(roulette) < p;
            f = select(roulette && survive, f * (1.0 / p), f);
            go_on = go_on && !(roulette && !survive);
        }
        // A black surface (the light, the front wall) ends the path before any more numbers are drawn.
        go_on = go_on && !is_black(_throughput * f);

        const LaneMask diffuse = go_on && material == static_cast<double>(Material::diffuse);
        const LaneMask specular = go_on && material == static_cast<double>(Material::specular);
        const LaneMask glass = go_on && material == static_cast<double>(Material::glass);

        LaneVec3 next_direction = _direction;
        LaneVec3 next_throughput = _throughput * f;
        if (stdx::any_of(diffuse)) {
            if (_nee) {
                const LaneVec3 direct =
                    direct_light(diffuse, select(hit, id, -2.0), x, nl, _throughput * f, rays);
                _total = select(diffuse, _total + direct, _total);
            }
            const Lanes u1 = _sampler.next(diffuse);
            const Lanes u2 = _sampler.next(diffuse);
            next_direction = select(diffuse, sample_cosine_hemisphere(nl, u1, u2), next_direction);
        }
        if (_nee) {
            const LaneMask scattered = diffuse || specular || glass;
            _count_emission = select_mask(scattered, !diffuse, _count_emission);
            _from_diffuse = select(diffuse, id, select(scattered, Lanes(-1.0), _from_diffuse));
        }
        const LaneVec3 reflected = d - n * 2.0 * dot(n, d);  // reflect(d, n)
        next_direction = select(specular, reflected, next_direction);
        if (stdx::any_of(glass)) {
            refract_or_reflect(glass, x, d, n, f, reflected, next_direction, next_throughput);
        }
        _origin = select(go_on, x, _origin);
        _direction = next_direction;
        _throughput = select(go_on, next_throughput, _throughput);
        return _active && !(go_on && !is_black(_throughput));
    }

    /// `a` where `mask` is set, else `b`.
    static LaneMask select_mask(const LaneMask& mask, const LaneMask& a, const LaneMask& b) {
        return (mask && a) || (!mask && b);
    }

    /// direct_light() of nee_integrator.cpp in the lanes of `diffuse`: one area sample of each
    /// emitter's cap, its shadow ray, and the light it brings, with the same operations and draws.
    LaneVec3 direct_light(const LaneMask& diffuse, const Lanes& shaded, const LaneVec3& x, const LaneVec3& nl,
                          const LaneVec3& weight, std::uint64_t& rays) {
        LaneVec3 sum;
        for (const Emitter& emitter : _emitters) {
            const Lanes u1 = _sampler.next(diffuse);  // both drawn before any test
            const Lanes u2 = _sampler.next(diffuse);
            const auto index = static_cast<std::size_t>(emitter.sphere);
            const Sphere& light = _scene.spheres[index];
            LaneMask cast = diffuse && shaded != static_cast<double>(emitter.sphere);
            if (!stdx::any_of(cast)) {
                continue;
            }
            const LaneCap cap = cap_to_sample(_scene, light, emitter, x);
            const LaneVec3 y = sample_cap_point(light, cap, u1, u2);
            const LaneVec3 to_y = y - x;
            const Lanes dist2 = dot(to_y, to_y);
            cast = cast && dist2 > kIntersectEpsilon * kIntersectEpsilon;
            const Lanes dist = stdx::sqrt(dist2);
            const LaneVec3 w = to_y * (1.0 / dist);
            const Lanes cos_x = dot(nl, w);
            cast = cast && cos_x > 0.0;
            if (!stdx::any_of(cast)) {
                continue;
            }
            rays += static_cast<std::uint64_t>(stdx::popcount(cast));
            Lanes t;
            Lanes hit_id;
            LaneMask reached = cast && intersect(_spheres, x, w, t, hit_id) &&
                               hit_id == static_cast<double>(emitter.sphere) &&
                               stdx::abs(t - dist) <= 1e-6 * dist + 1e-4;
            if (_has_shapes && stdx::any_of(reached)) {
                // A cylinder or triangle strictly nearer than the emitter hides it (Scene::intersect()).
                for (std::size_t l = 0; l < kLaneCount; ++l) {
                    if (reached[l]) {
                        Hit h{t[l], emitter.sphere, Shape::sphere, CylinderPart::side};
                        _scene.intersect_shapes({lane(x, l), lane(w, l)}, h);
                        reached[l] = h.kind == Shape::sphere;
                    }
                }
            }
            const Lanes cos_y = stdx::abs(dot(normalize(y - broadcast(light.center)), w));
            const Lanes area = 2.0 * std::numbers::pi * light.radius * cap.height;
            const LaneVec3 brought =
                weight * broadcast(light.emission) * (cos_x * cos_y * area / (std::numbers::pi * dist2));
            sum = select(reached, sum + brought, sum);
        }
        return sum;
    }

    /// The glass case of radiance(): refract() per lane, then one branch chosen at random or, up to
    /// kGlassSplitDepth, both followed (refraction waits on the lane's stack).
    void refract_or_reflect(const LaneMask& glass, const LaneVec3& x, const LaneVec3& d, const LaneVec3& n,
                            const LaneVec3& f, const LaneVec3& reflected, LaneVec3& next_direction,
                            LaneVec3& next_throughput) {
        // refract(d, n, kAirIndex, kGlassIndex) from optics.hpp, lane by lane.
        const LaneMask into = dot(n, d) < 0.0;
        const LaneVec3 nl = select(into, n, -n);
        const Lanes nnt = select(into, Lanes(kAirIndex / kGlassIndex), Lanes(kGlassIndex / kAirIndex));
        const Lanes ddn = dot(d, nl);
        const Lanes cos2t = 1.0 - nnt * nnt * (1.0 - ddn * ddn);
        const LaneMask total_reflection = cos2t < 0.0;
        const LaneVec3 tdir = normalize(
            d * nnt - n * (select(into, Lanes(1.0), Lanes(-1.0)) * (ddn * nnt + stdx::sqrt(cos2t))));
        constexpr double kDifference = kGlassIndex - kAirIndex;
        constexpr double kSum = kGlassIndex + kAirIndex;
        const double r0 = kDifference * kDifference / (kSum * kSum);
        const Lanes c = 1.0 - select(into, -ddn, dot(tdir, n));
        const Lanes re = r0 + (1.0 - r0) * c * c * c * c * c;
        const Lanes tr = 1.0 - re;

        const LaneVec3 thr_f = _throughput * f;
        const LaneMask reflect_only = glass && total_reflection;
        next_direction = select(reflect_only, reflected, next_direction);  // throughput * f already

        const LaneMask choose = glass && !total_reflection && _depth > static_cast<double>(kGlassSplitDepth);
        if (stdx::any_of(choose)) {
            // One branch, reflection with probability P = 1/4 + Re/2.
            const Lanes p = 0.25 + 0.5 * re;
            const LaneMask take_reflection = _sampler.next(choose) < p;
            next_direction = select(choose, select(take_reflection, reflected, tdir), next_direction);
            next_throughput = select(
                choose, select(take_reflection, thr_f * (re / p), thr_f * (tr / (1.0 - p))), next_throughput);
        }
        const LaneMask split = glass && !total_reflection && _depth <= static_cast<double>(kGlassSplitDepth);
        if (stdx::any_of(split)) {
            // Follow both: refraction waits, reflection goes on now.
            const LaneVec3 refracted_throughput = thr_f * tr;
            for (std::size_t l = 0; l < kLaneCount; ++l) {
                if (split[l] && !is_black(lane(refracted_throughput, l))) {
                    push(l, {{lane(x, l), lane(tdir, l)}, lane(refracted_throughput, l), _depth[l]});
                }
            }
            next_direction = select(split, reflected, next_direction);
            next_throughput = select(split, thr_f * re, next_throughput);
        }
    }

    void push(std::size_t l, const PendingBranch& branch) {
        // At most one branch waits per splitting depth (see integrator.cpp); kept in release builds
        // as a crash is better than a silent overwrite.
        if (_pending_count[l] >= kGlassSplitDepth) {
            std::abort();
        }
        _pending[l][static_cast<std::size_t>(_pending_count[l]++)] = branch;
    }

    /// Lane `l`'s branch is done: it resumes a waiting branch, or its sample is done.
    void end_branch(std::size_t l) {
        if (_pending_count[l] > 0) {
            const PendingBranch& branch = _pending[l][static_cast<std::size_t>(--_pending_count[l])];
            set_lane(_origin, l, branch.ray.origin);
            set_lane(_direction, l, branch.ray.direction);
            set_lane(_throughput, l, branch.throughput);
            _depth[l] = branch.depth;
            _count_emission[l] = branch.count_emission;
            _from_diffuse[l] = branch.from_diffuse;
            return;
        }
        _sums.finish(_sample_of[l], lane(_total, l));
        start_next_sample(l);
    }

    /// The primary rays of camera samples first.. (as many as there are lanes, or fewer at the end),
    /// computed side by side: the camera's two numbers and ray for each, as start_next_sample() needs.
    void prepare_primary_rays(std::size_t first) {
        _batch_first = first;
        const auto per_pixel = 4 * static_cast<std::size_t>(_samples);
        std::array<double, kLaneCount> x{};
        std::array<double, kLaneCount> subpixel{};
        std::array<double, kLaneCount> sample{};
        for (std::size_t l = 0; l < kLaneCount; ++l) {
            const std::size_t g =
                std::min(first + l, _sample_count - 1);  // lanes past the end repeat the last
            x[l] = static_cast<double>(_first_x + static_cast<int>(g / per_pixel));
            subpixel[l] = static_cast<double>(g / static_cast<std::size_t>(_samples) % 4);
            sample[l] = static_cast<double>(g % static_cast<std::size_t>(_samples));
        }
        const Lanes x_lanes(x.data(), stdx::element_aligned);
        const Lanes subpixel_lanes(subpixel.data(), stdx::element_aligned);
        const Lanes sample_lanes(sample.data(), stdx::element_aligned);
        const Lanes y_lanes = static_cast<double>(_camera_y);
        // Dimensions 0 and 1 of each stream (Philox block 0) jitter the ray by the tent filter.
        const std::array<Lanes, 2> u = philox_uniform_pair_lanes(
            to_u64_exact(x_lanes), to_u64_exact(y_lanes), to_u64_exact(subpixel_lanes),
            to_u64_exact(sample_lanes), LaneU64(0), LaneU64(_frame));
        const auto tent = [](const Lanes& v) {  // tent_offset() per lane
            const Lanes r = 2.0 * v;
            return select(r < 1.0, stdx::sqrt(r) - 1.0, 1.0 - stdx::sqrt(2.0 - r));
        };
        const Lanes sy = floor_nonnegative(subpixel_lanes * 0.5);  // subpixel = 2 sy + sx
        const Lanes sx = subpixel_lanes - 2.0 * sy;
        _camera.primary_ray_from_offsets(x_lanes, y_lanes, sx, sy, tent(u[0]), tent(u[1]), _batch_origin,
                                         _batch_direction);
    }

    /// Lane `l` starts the next camera sample, or goes idle if none may start.
    void start_next_sample(std::size_t l) {
        if (_next_sample >= _sample_count || _next_sample >= _sums.limit()) {
            _active[l] = false;
            // Idle lanes revive when the window moves on: the next finished sample restarts them.
            _waiting = _next_sample < _sample_count;
            return;
        }
        const std::size_t g = _next_sample++;
        if (g >= _batch_first + kLaneCount || g < _batch_first) {
            prepare_primary_rays(g);
        }
        const std::size_t b = g - _batch_first;
        const auto per_pixel = 4 * static_cast<std::size_t>(_samples);
        const SampleKey key{static_cast<std::uint32_t>(_first_x + static_cast<int>(g / per_pixel)),
                            static_cast<std::uint32_t>(_camera_y),
                            static_cast<std::uint32_t>(g / static_cast<std::size_t>(_samples) % 4),
                            static_cast<std::uint32_t>(g % static_cast<std::size_t>(_samples)), _frame};
        _sampler.start(l, key, 2);  // after the camera's two numbers
        _origin.x[l] = _batch_origin.x[b];
        _origin.y[l] = _batch_origin.y[b];
        _origin.z[l] = _batch_origin.z[b];
        _direction.x[l] = _batch_direction.x[b];
        _direction.y[l] = _batch_direction.y[b];
        _direction.z[l] = _batch_direction.z[b];
        set_lane(_throughput, l, {1.0, 1.0, 1.0});
        set_lane(_total, l, {});
        _depth[l] = 0.0;
        _count_emission[l] = true;
        _from_diffuse[l] = -1.0;
        _sample_of[l] = g;
        _active[l] = true;
        if (_waiting) {
            _waiting = false;
            for (std::size_t other = 0; other < kLaneCount; ++other) {
                if (!_active[other]) {
                    start_next_sample(other);
                }
            }
        }
    }

    const Scene& _scene;
    bool _nee;                       // explicit light sampling (radiance_nee()) instead of radiance()
    bool _has_shapes;                // cylinders or triangles besides the spheres
    std::vector<Emitter> _emitters;  // what explicit light sampling samples
    SphereTable _spheres;
    const Camera& _camera;
    int _camera_y;
    int _first_x;
    int _samples;
    std::size_t _sample_count;  // camera samples in all: 4 sub-pixels x samples per pixel
    OrderedSums _sums;
    std::uint32_t _frame;  // the animation frame: the last word of every Philox counter (sampler.hpp)
    std::size_t _next_sample = 0;
    bool _waiting = false;  // some lane went idle although samples remain
    // The primary rays of camera samples _batch_first.., one per lane (prepare_primary_rays()).
    std::size_t _batch_first = 0;
    LaneVec3 _batch_origin;
    LaneVec3 _batch_direction;

    // Per lane: the current branch, what the sample has gathered, its random numbers.
    LaneVec3 _origin;
    LaneVec3 _direction;
    LaneVec3 _throughput;
    LaneVec3 _total;
    Lanes _depth = 0.0;
    LaneMask _count_emission{true};  // explicit light sampling: emission met next counts (not after diffuse)
    Lanes _from_diffuse = -1.0;      // explicit light sampling: sphere of the diffuse vertex left, or -1
    LaneMask _active{false};
    LaneSampler _sampler;
    std::array<std::size_t, kLaneCount> _sample_of{};
    std::array<std::array<PendingBranch, kGlassSplitDepth>, kLaneCount> _pending{};
    std::array<int, kLaneCount> _pending_count{};
};

}  // namespace

void render_pixels_packet(const Scene& scene, const Camera& camera, Integrator integrator, int camera_y,
                          int first_x, int samples_per_subpixel, std::span<Vec3> out, RenderCounts& counts,
                          std::size_t window, std::uint32_t frame) {
    if (window == 0) {
        throw SettingsError("The packet integrator's window must hold at least one sample.");
    }
    PacketTracer(scene, camera, integrator, camera_y, first_x, samples_per_subpixel, out, window, frame)
        .run(counts);
}

}  // namespace pt
