#include <cmath>

#include <pt/motion.hpp>
#include <pt/scene.hpp>
#include <pt/trig.hpp>

namespace pt {

Vec3 displacement(const SineMotion& motion, int frame) {
    // Reduce to a fraction of a turn in [0, 1) first: floor and the subtraction are exact, and
    // cos_sin_turns() is exact in its reduction, so only + - * / and sqrt decide the bits.
    const double turns = static_cast<double>(frame) / motion.period_frames + motion.phase_turns;
    const double u = turns - std::floor(turns);
    const double sine = cos_sin_turns(u < 1.0 ? u : 0.0).sin;
    return motion.axis * (motion.amplitude * sine);
}

Scene scene_at_frame(const Scene& scene, int frame) {
    Scene posed = scene;
    posed.motions.clear();
    for (const SphereMotion& m : scene.motions) {
        posed.spheres[m.sphere].center = scene.spheres[m.sphere].center + displacement(m.sine, frame);
    }
    return posed;
}

}  // namespace pt
