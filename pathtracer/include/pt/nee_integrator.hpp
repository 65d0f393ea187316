#pragma once

#include <cstdint>
#include <span>

#include <pt/light_sampling.hpp>
#include <pt/ray.hpp>
#include <pt/sampler.hpp>
#include <pt/scene.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// One-sample estimate of the radiance arriving along `ray`, like radiance() but with explicit light
/// sampling ("next event estimation") at every diffuse vertex; adds the number of rays it casts
/// (scene intersections: camera, bounce and shadow rays) to `rays`.
///
/// Has the same expectation as radiance() when `emitters` comes from find_emitters(scene): at a
/// diffuse vertex x each emitter is sampled once, by area over the cap cap_to_sample() picks (which
/// holds every point of it x can see), and a shadow ray checks that the sampled point is the first
/// thing hit; light reaching a diffuse vertex is then counted by this estimate only, and the
/// bounced ray ignores the emission of what it hits. After mirrors and glass, and from the camera,
/// emission is counted as radiance() counts it (so caustics through the glass ball still appear,
/// found by the bounced paths alone). Emission NEE cannot sample is always counted when hit: an
/// emitting sphere not listed in `emitters`, and the sphere a diffuse vertex lies on (NEE skips it:
/// seen from outside a sphere cannot light itself, but from inside it can).
///
/// Random numbers, in addition to radiance()'s: a diffuse vertex draws two per emitter, in the
/// order of `emitters`, after the roulette and before its bounce's two; always, even for a sample
/// then rejected, so a vertex uses a fixed number of dimensions. The same camera sample therefore
/// always gives the same bits, but not the same paths as radiance() (whose bounces use other
/// dimensions). Only + - * / sqrt, as the determinism contract in sampler.hpp asks; allocates
/// nothing; never returns NaN or infinity for finite scenes.
Vec3 radiance_nee(const Scene& scene, std::span<const Emitter> emitters, const Ray& ray, PathSampler& sampler,
                  std::uint64_t& rays);

}  // namespace pt
