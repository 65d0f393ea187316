#pragma once
// Animation: how a sphere moves over the frames of an animation (docs/SCENES.md, "motion").
//
// Time is counted in frames, never in seconds: frame k of a scene is the same picture whatever
// frame rate a video of it is played at (--fps changes only the video).

#include <cstddef>
#include <vector>

#include <pt/vec3.hpp>

namespace pt {

struct Scene;

/// Largest frame index plus one (`--frames` at most this): keeps frame * rows far from overflow and
/// the frame index a 32-bit word of the random numbers' counter (sampler.hpp).
inline constexpr int kMaxFrames = 100000;

/// A sphere's centre moving along a sine: at frame k it is
///
///     position + axis * amplitude * sin(2 pi (k / period_frames + phase_turns))
///
/// with sin computed by cos_sin_turns() (trig.hpp), so the bits do not depend on the CPU. At frame 0
/// with phase 0 the sine is exactly 0 and the centre is exactly `position`.
struct SineMotion {
    Vec3 axis{1.0, 0.0, 0.0};    ///< Unit direction of the movement.
    double amplitude = 0.0;      ///< Largest distance from `position`, in scene units (may be negative).
    double period_frames = 1.0;  ///< Frames per full swing, > 0 (need not be an integer).
    double phase_turns =
        0.0;  ///< Where in its swing the sphere is at frame 0, in periods (0.25: at +amplitude).
};

/// The motion of one sphere of a Scene.
struct SphereMotion {
    std::size_t sphere = 0;  ///< Index into Scene::spheres.
    SineMotion sine;         ///< How it moves.
};

/// How far `motion` has moved its sphere from its position at frame `frame` (>= 0).
Vec3 displacement(const SineMotion& motion, int frame);

/// `scene` as it is at frame `frame` (>= 0): every moving sphere's centre displaced, and no motions
/// left, so the renderer sees a still scene. A scene without motions is returned unchanged.
Scene scene_at_frame(const Scene& scene, int frame);

}  // namespace pt
