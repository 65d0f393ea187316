#pragma once

#include <vector>

#include <pt/camera.hpp>
#include <pt/motion.hpp>
#include <pt/ray.hpp>
#include <pt/sphere.hpp>

namespace pt {

/// The nearest surface a ray hits.
struct Hit {
    double t = 0.0;  ///< Distance along the ray.
    int index = -1;  ///< Index of the sphere in Scene::spheres.
};

/// A list of spheres and the camera that looks at them.
struct Scene {
    /// Distances at or beyond this count as "nothing hit" (smallpt's inf).
    static constexpr double kFarAway = 1e20;

    std::vector<Sphere> spheres;  ///< All objects; lights are spheres with non-zero emission.
    CameraPose camera;            ///< Camera position and direction.
    /// Spheres that move over the frames of an animation (pt/motion.hpp); empty for a still scene.
    /// The renderer refuses a scene with motions: pose it first with scene_at_frame().
    std::vector<SphereMotion> motions;

    /// The nearest hit along `ray`, or false if the ray escapes.
    ///
    /// Spheres are tested from the last to the first and a hit replaces the current one only if it
    /// is strictly nearer, as in smallpt, so exact ties resolve to the same sphere.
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
        hit = {nearest, index};
        return nearest < kFarAway;
    }
};

/// smallpt's Cornell box: red left wall, blue right wall, white back, floor and ceiling, a black
/// front wall behind the camera, a mirror ball, a glass ball and a large spherical light poking
/// through the ceiling, seen by smallpt's camera.
Scene cornell_box();

}  // namespace pt
