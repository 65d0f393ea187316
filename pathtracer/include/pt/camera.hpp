#pragma once

#include <cmath>

#include <pt/ray.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// Where the camera sits and where it looks; the film size is supplied when rendering.
struct CameraPose {
    Vec3 origin;                 ///< Eye position.
    Vec3 direction;              ///< Unit viewing direction (through the image centre).
    double film_scale = 0.5135;  ///< Half-height of the film at unit distance (smallpt's field of view).
};

/// Maps a uniform number in [0, 1) to an offset in [-1, 1) distributed with the tent (triangle)
/// density, the reconstruction filter smallpt uses within each sub-pixel.
inline double tent_offset(double u) {
    const double r = 2.0 * u;
    return r < 1.0 ? std::sqrt(r) - 1.0 : 1.0 - std::sqrt(2.0 - r);
}

/// smallpt's pinhole camera for a film of width x height pixels, each split into 2x2 sub-pixels.
///
/// Pixel coordinates are the camera's: x grows to the right and y grows UPWARDS (y = 0 is the
/// bottom row of the picture); converting to framebuffer rows is the renderer's job.
class Camera {
public:
    /// A camera with `pose` whose film is `width` x `height` pixels (both positive).
    Camera(const CameraPose& pose, int width, int height)
        : _origin(pose.origin),
          _direction(pose.direction),
          _cx{width * pose.film_scale / height, 0.0, 0.0},
          _cy(normalize(cross(_cx, pose.direction)) * pose.film_scale),
          _width(width),
          _height(height) {}

    /// The primary ray through sub-pixel (`sx`, `sy`) in {0,1}^2 of pixel (`x`, `y`), jittered by the
    /// tent filter with the uniform numbers `u1` (horizontal) and `u2` (vertical) in [0, 1).
    ///
    /// The ray starts 140 units along its own unit direction, inside the box past the front wall.
    /// That is what smallpt computes when compiled: its `Ray(cam.o + d*140, d.norm())` normalises
    /// `d` in place, and GCC and Clang evaluate that argument first. Offsetting by the unnormalised
    /// `d` instead (up to 1.09 long in the corners) would start the top rows' rays above the ceiling.
    Ray primary_ray(int x, int y, int sx, int sy, double u1, double u2) const {
        Ray ray;
        primary_ray_from_offsets<double>(x, y, sx, sy, tent_offset(u1), tent_offset(u2), ray.origin,
                                         ray.direction);
        return ray;
    }

    /// The primary ray of primary_ray() from the tent offsets `dx` and `dy` already drawn; `T` is
    /// double, or a pack of lanes for several rays at once (the same operations in each lane).
    template <class T>
    void primary_ray_from_offsets(const T& x, const T& y, const T& sx, const T& sy, const T& dx, const T& dy,
                                  BasicVec3<T>& origin, BasicVec3<T>& direction) const {
        const BasicVec3<T> cx{_cx.x, _cx.y, _cx.z};
        const BasicVec3<T> cy{_cy.x, _cy.y, _cy.z};
        const BasicVec3<T> ahead{_direction.x, _direction.y, _direction.z};
        direction = normalize(cx * (((sx + 0.5 + dx) / 2 + x) / _width - 0.5) +
                              cy * (((sy + 0.5 + dy) / 2 + y) / _height - 0.5) + ahead);
        origin = BasicVec3<T>{_origin.x, _origin.y, _origin.z} + direction * 140.0;
    }

private:
    Vec3 _origin;
    Vec3 _direction;
    Vec3 _cx;  // film axis to the right, scaled by the aspect ratio
    Vec3 _cy;  // film axis upwards
    double _width;
    double _height;
};

}  // namespace pt
