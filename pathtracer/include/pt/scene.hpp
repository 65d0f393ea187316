#pragma once

#include <vector>

#include <pt/bvh.hpp>
#include <pt/camera.hpp>
#include <pt/cylinder.hpp>
#include <pt/motion.hpp>
#include <pt/ray.hpp>
#include <pt/sphere.hpp>
#include <pt/triangle.hpp>

namespace pt {

/// The kinds of object a scene holds.
enum class Shape {
    sphere,    ///< Scene::spheres.
    cylinder,  ///< Scene::cylinders.
    triangle,  ///< Scene::triangles.
};

/// The nearest surface a ray hits.
struct Hit {
    double t = 0.0;                          ///< Distance along the ray.
    int index = -1;                          ///< Index in the list of its kind (Scene::spheres...).
    Shape kind = Shape::sphere;              ///< Which list `index` is in.
    CylinderPart part = CylinderPart::side;  ///< Cylinders: the part hit.
};

/// What the integrators need to know of the point a ray hit.
struct SurfacePoint {
    Vec3 normal;        ///< Outward unit normal (geometric); the integrators turn it to face the ray.
    Vec3 emission;      ///< Emitted radiance (zero except on spheres).
    Vec3 colour;        ///< Reflectance/transmittance.
    Material material;  ///< Scattering model.
};

/// Spheres, cylinders and triangles, and the camera that looks at them.
struct Scene {
    /// Distances at or beyond this count as "nothing hit" (smallpt's inf).
    static constexpr double kFarAway = 1e20;
    /// Above this many triangles, build_bvh() puts them under a bounding volume hierarchy; at or
    /// below it testing each is about as fast.
    static constexpr std::size_t kBvhMinTriangles = 32;

    std::vector<Sphere> spheres;      ///< Spheres; lights are spheres with non-zero emission.
    std::vector<Cylinder> cylinders;  ///< Capped cylinders (none emit).
    std::vector<Triangle> triangles;  ///< Triangles, those of meshes included (none emit).
    Bvh bvh;                          ///< Over `triangles` once build_bvh() made it; else empty.
    CameraPose camera;                ///< Camera position and direction.
    /// Spheres that move over the frames of an animation (pt/motion.hpp); empty for a still scene.
    /// The renderer refuses a scene with motions: pose it first with scene_at_frame().
    std::vector<SphereMotion> motions;

    /// Builds `bvh` over `triangles` if there are more than kBvhMinTriangles, else empties it. Call
    /// it after changing `triangles`: intersect() uses the tree whenever it is not empty.
    void build_bvh();

    /// The nearest hit along `ray`, or false if the ray escapes.
    ///
    /// Objects are tested in one fixed order: spheres from the last to the first, then cylinders
    /// from the last to the first, then triangles, and a hit replaces the current one only if it is
    /// strictly nearer, as in smallpt; so of hits at exactly the same distance the one met first in
    /// that order wins (a sphere before a cylinder before a triangle; of two spheres, cylinders or
    /// triangles, the one later in its list). The bounding volume hierarchy keeps that rule whatever
    /// order it visits the triangles in (Bvh::intersect()). Scenes of spheres only take the sphere
    /// loop and one test of two sizes.
    bool intersect(const Ray& ray, Hit& hit) const {
        double nearest = kFarAway;
        int index = -1;
        for (int i = static_cast<int>(spheres.size()); i-- > 0;) {
            const double t = spheres[static_cast<std::size_t>(i)].intersect(ray);
            if (t != 0.0 && t < nearest) {
                nearest = t;
                index = i;
            }
        }
        hit = {nearest, index, Shape::sphere, CylinderPart::side};
        if (!cylinders.empty() || !triangles.empty()) {
            intersect_shapes(ray, hit);
        }
        return hit.t < kFarAway;
    }

    /// The rest of intersect() after the spheres: offers `ray` the cylinders, then the triangles,
    /// each replacing `hit` (the nearest sphere hit, or t = kFarAway and index -1) if strictly
    /// nearer. The packet integrator calls it per lane after its own sphere test.
    void intersect_shapes(const Ray& ray, Hit& hit) const;

    /// The surface at `x`, the point where a ray met `hit` (a hit intersect() returned).
    ///
    /// A sphere's normal is normalize(x - centre), smallpt's operations; a cylinder's comes from
    /// Cylinder::normal_at(), a triangle's is its geometric normal.
    SurfacePoint surface_at(const Hit& hit, const Vec3& x) const {
        if (hit.kind == Shape::sphere) {
            const Sphere& s = spheres[static_cast<std::size_t>(hit.index)];
            return {normalize(x - s.center), s.emission, s.colour, s.material};
        }
        return shape_surface_at(hit, x);
    }

private:
    SurfacePoint shape_surface_at(const Hit& hit, const Vec3& x) const;
};

/// smallpt's Cornell box: red left wall, blue right wall, white back, floor and ceiling, a black
/// front wall behind the camera, a mirror ball, a glass ball and a large spherical light poking
/// through the ceiling, seen by smallpt's camera.
Scene cornell_box();

}  // namespace pt
