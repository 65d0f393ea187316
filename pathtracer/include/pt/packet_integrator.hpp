#pragma once

#include <cstdint>
#include <span>

#include <pt/camera.hpp>
#include <pt/scene.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// What a render did: camera samples taken and rays traced (every intersection query: camera rays,
/// bounces, both branches of a glass split, and shadow rays).
struct RenderCounts {
    std::uint64_t samples = 0;  ///< Camera samples.
    std::uint64_t rays = 0;     ///< Rays intersected with the scene.

    /// Adds `other`'s counts.
    RenderCounts& operator+=(const RenderCounts& other) {
        samples += other.samples;
        rays += other.rays;
        return *this;
    }
};

/// Which estimator of the radiance a camera sample computes.
enum class Integrator {
    path,  ///< smallpt's path tracing (radiance() in integrator.hpp); the default.
    nee,   ///< Path tracing with explicit light sampling at diffuse vertices (radiance_nee()).
};

/// How many camera samples the lanes may run ahead of the oldest unfinished one (see
/// render_pixels_packet()): enough that a long path in one lane rarely holds up the others (a sample
/// takes about 7 rays in the Cornell box).
inline constexpr std::size_t kDefaultPacketWindow = 256;

/// Renders the pixels first_x, first_x + 1, ... of camera row `camera_y` (0 = bottom) into `out`
/// with `integrator`, smallpt's way (2x2 sub-pixels of `samples_per_subpixel` tent-filtered paths, each
/// sub-pixel's mean clamped, then averaged), following kLaneCount paths at once, one per SIMD lane.
///
/// Gives the very bits of the scalar reference (radiance() or radiance_nee() per sample, summed in
/// sample order): every
/// lane computes its path with the scalar code's operations, and the finished samples are summed in
/// their fixed order whatever order the lanes finish them in. When a lane's path ends it takes the
/// next camera sample at once, so lanes do not wait for the longest path of a group; finished samples
/// wait for their turn in a window of `window` samples, and a lane that would start a sample beyond it
/// waits instead (a smaller window only costs speed; tests use tiny ones). Adds what it did to
/// `counts`. `frame` is the animation frame, which keys the random numbers (sampler.hpp; 0 for a
/// still image). Throws pt::SettingsError for a window of 0.
void render_pixels_packet(const Scene& scene, const Camera& camera, Integrator integrator, int camera_y,
                          int first_x, int samples_per_subpixel, std::span<Vec3> out, RenderCounts& counts,
                          std::size_t window = kDefaultPacketWindow, std::uint32_t frame = 0);

}  // namespace pt
