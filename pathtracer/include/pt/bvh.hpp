#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <pt/ray.hpp>
#include <pt/triangle.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// An axis-aligned box.
struct Aabb {
    Vec3 lo{1e300, 1e300, 1e300};     ///< Smallest corner (empty: above hi).
    Vec3 hi{-1e300, -1e300, -1e300};  ///< Largest corner.

    /// Grows the box to contain `p`.
    void grow(const Vec3& p);
    /// Grows the box to contain `other`.
    void grow(const Aabb& other);
};

/// A bounding volume hierarchy over a list of triangles, so that a ray tests a few boxes and a few
/// triangles instead of all of them.
///
/// Built once, deterministically (no threads, no hashing, no random choice: the same list gives the
/// same tree on every rank and every run), by splitting at the median of the triangles' centroids
/// along the longest axis of their centroids' box, the triangles ordered by (centroid, index) so
/// that equal centroids split the same way everywhere, until at most kLeafSize remain (pbrt 3rd ed.,
/// section 4.3, "Bounding Volume Hierarchies", SplitMethod::EqualCounts). Nodes are stored depth
/// first, a node's first child right after it (pbrt's LinearBVHNode).
///
/// The tree only says which triangles to test; which triangle wins does not depend on it: see
/// intersect().
class Bvh {
public:
    /// Most triangles in a leaf.
    static constexpr std::size_t kLeafSize = 4;

    /// An empty hierarchy (nothing built).
    Bvh() = default;

    /// The hierarchy over `triangles` (at most 2^31 - 1 of them).
    explicit Bvh(std::span<const Triangle> triangles);

    /// Whether nothing was built.
    bool empty() const { return _nodes.empty(); }
    /// How many triangles it was built over.
    std::size_t size() const { return _order.size(); }
    /// How many nodes it has (for tests).
    std::size_t node_count() const { return _nodes.size(); }

    /// Offers `ray` every triangle of `triangles` (the list it was built over) whose box it may meet
    /// before `nearest`: a triangle hit at t replaces (nearest, index) if t < nearest, or if t ==
    /// nearest and `index` >= 0 is a triangle of lower index. That is the result of testing the
    /// triangles from the last to the first and keeping strictly nearer hits, smallpt's sphere rule,
    /// whatever order the tree visits them in; `index` = -1 on entry says that the current nearest
    /// is not a triangle (an equal triangle hit does not replace it).
    ///
    /// Boxes are tested by slabs (T. Kay, J. Kajiya, "Ray Tracing Complex Scenes", SIGGRAPH 1986),
    /// with comparisons that ignore the NaN of 0 * infinity, and made conservative two ways: each box
    /// is padded when built, and the far distance of each slab is enlarged by 2 gamma_3 (T. Ize,
    /// "Robust BVH Ray Traversal", JCGT 2(2), 2013), so that no triangle the brute-force test would
    /// hit is ever skipped through rounding.
    void intersect(std::span<const Triangle> triangles, const Ray& ray, double& nearest, int& index) const;

private:
    struct Node {
        Aabb box;
        std::uint32_t offset = 0;  // a leaf: its first entry of _order; otherwise its second child
        std::uint32_t count = 0;   // a leaf: its number of triangles; 0 for an inner node
        std::uint32_t axis = 0;    // an inner node: the axis it splits
    };

    std::uint32_t build(std::span<const Triangle> triangles, std::vector<Vec3>& centroids,
                        std::uint32_t begin, std::uint32_t end);

    std::vector<Node> _nodes;
    std::vector<std::uint32_t> _order;  // triangle indices, each leaf's contiguous
};

}  // namespace pt
