#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <utility>

#include <pt/bvh.hpp>

namespace pt {
namespace {

double component(const Vec3& v, std::uint32_t axis) { return axis == 0 ? v.x : axis == 1 ? v.y : v.z; }

/// How much every box is grown on each side, relative to the largest coordinate magnitude of the
/// box (and at least this much absolutely): far more than the rounding of the Moller-Trumbore test
/// or of the slab test (1e-16 relative), far less than anything a scene can resolve (kIntersectEpsilon).
constexpr double kBoxPadding = 1e-9;

Aabb padded(Aabb box) {
    const double size = std::fmax(std::fmax(std::fmax(std::fabs(box.lo.x), std::fabs(box.hi.x)),
                                            std::fmax(std::fabs(box.lo.y), std::fabs(box.hi.y))),
                                  std::fmax(std::fabs(box.lo.z), std::fabs(box.hi.z)));
    const double pad = kBoxPadding * (1.0 + size);
    box.lo = box.lo - Vec3{pad, pad, pad};
    box.hi = box.hi + Vec3{pad, pad, pad};
    return box;
}

Aabb bounds(const Triangle& t) {
    Aabb box;
    box.grow(t.v0);
    box.grow(t.v0 + t.edge1);
    box.grow(t.v0 + t.edge2);
    return box;
}

/// 1 + 2 gamma_3, where gamma_n = n u / (1 - n u) bounds the relative error of n roundings (u = 2^-53):
/// Ize's factor for the far slab distance.
constexpr double kFarScale = 1.0 + 2.0 * (3.0 * 0x1p-53 / (1.0 - 3.0 * 0x1p-53));

/// Whether `ray` (with reciprocal direction `inv`) meets `box` at a distance in [0, limit].
bool meets(const Aabb& box, const Ray& ray, const Vec3& inv, double limit) {
    double t_min = 0.0;
    double t_max = limit;
    for (std::uint32_t axis = 0; axis < 3; ++axis) {
        const double o = component(ray.origin, axis);
        const double i = component(inv, axis);
        double near = (component(box.lo, axis) - o) * i;
        double far = (component(box.hi, axis) - o) * i;
        if (i < 0.0) {
            std::swap(near, far);
        }
        far *= kFarScale;
        // Written so that a NaN (0 * infinity: a ray in a slab's plane) leaves the bound unchanged.
        t_min = near > t_min ? near : t_min;
        t_max = far < t_max ? far : t_max;
        if (t_min > t_max) {
            return false;
        }
    }
    return true;
}

}  // namespace

void Aabb::grow(const Vec3& p) {
    lo = {std::fmin(lo.x, p.x), std::fmin(lo.y, p.y), std::fmin(lo.z, p.z)};
    hi = {std::fmax(hi.x, p.x), std::fmax(hi.y, p.y), std::fmax(hi.z, p.z)};
}

void Aabb::grow(const Aabb& other) {
    grow(other.lo);
    grow(other.hi);
}

Bvh::Bvh(std::span<const Triangle> triangles) {
    if (triangles.empty()) {
        return;
    }
    if (triangles.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
        std::abort();  // the scene file's limits keep far below; a bug, not bad input
    }
    const auto n = static_cast<std::uint32_t>(triangles.size());
    std::vector<Vec3> centroids;
    centroids.reserve(n);
    for (const Triangle& t : triangles) {
        centroids.push_back(t.v0 + (t.edge1 + t.edge2) * (1.0 / 3.0));
    }
    _order.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        _order[i] = i;
    }
    _nodes.reserve(2 * static_cast<std::size_t>(n) / kLeafSize + 1);
    build(triangles, centroids, 0, n);
}

std::uint32_t Bvh::build(std::span<const Triangle> triangles, std::vector<Vec3>& centroids,
                         std::uint32_t begin, std::uint32_t end) {
    // Build the node for _order[begin, end): its box, then a leaf or two halves.
    const auto self = static_cast<std::uint32_t>(_nodes.size());
    _nodes.emplace_back();
    Aabb box;
    Aabb centre_box;
    for (std::uint32_t k = begin; k < end; ++k) {
        box.grow(bounds(triangles[_order[k]]));
        centre_box.grow(centroids[_order[k]]);
    }
    _nodes[self].box = padded(box);
    if (end - begin <= kLeafSize) {
        _nodes[self].offset = begin;
        _nodes[self].count = end - begin;
        return self;
    }
    const Vec3 extent = centre_box.hi - centre_box.lo;
    const std::uint32_t axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                               : extent.y >= extent.z                       ? 1
                                                                            : 2;
    // A total order, so the split is the same whatever the sorting algorithm does with equal keys.
    std::sort(_order.begin() + begin, _order.begin() + end, [&](std::uint32_t a, std::uint32_t b) {
        const double ca = component(centroids[a], axis);
        const double cb = component(centroids[b], axis);
        return ca < cb || (ca == cb && a < b);
    });
    const std::uint32_t middle = begin + (end - begin) / 2;
    build(triangles, centroids, begin, middle);
    const std::uint32_t second = build(triangles, centroids, middle, end);
    _nodes[self].offset = second;
    _nodes[self].axis = axis;
    return self;
}

void Bvh::intersect(std::span<const Triangle> triangles, const Ray& ray, double& nearest, int& index) const {
    if (_nodes.empty()) {
        return;
    }
    const Vec3 inv{1.0 / ray.direction.x, 1.0 / ray.direction.y, 1.0 / ray.direction.z};
    // Depth first, the child on the ray's side of the split first: nearer hits come sooner and
    // prune more. A tree of 2^31 triangles in leaves of 4 is under 64 levels deep.
    std::array<std::uint32_t, 64> stack{};
    std::size_t size = 0;
    std::uint32_t at = 0;
    for (;;) {
        const Node& node = _nodes[at];
        if (meets(node.box, ray, inv, nearest)) {
            if (node.count > 0) {
                for (std::uint32_t k = node.offset; k < node.offset + node.count; ++k) {
                    const std::uint32_t i = _order[k];
                    const double t = triangles[i].intersect(ray);
                    const int candidate = static_cast<int>(i);
                    if (t != 0.0 && (t < nearest || (t == nearest && index >= 0 && candidate > index))) {
                        nearest = t;
                        index = candidate;
                    }
                }
            } else if (component(ray.direction, node.axis) < 0.0) {
                stack[size++] = at + 1;
                at = node.offset;
                continue;
            } else {
                stack[size++] = node.offset;
                ++at;
                continue;
            }
        }
        if (size == 0) {
            return;
        }
        at = stack[--size];
    }
}

}  // namespace pt
