#pragma once

#include <cstdint>

#include <pt/ray.hpp>
#include <pt/sampler.hpp>
#include <pt/scene.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// Bounces after which Russian roulette may end a path (smallpt: depth > 5).
inline constexpr int kRouletteDepth = 5;

/// Bounces up to which a path that meets glass follows both the reflected and the refracted ray
/// instead of choosing one at random (smallpt: depth <= 2).
inline constexpr int kGlassSplitDepth = 2;

/// One-sample estimate of the radiance arriving along `ray`, drawing random numbers from `sampler`.
///
/// smallpt's estimator (diffuse cosine sampling, mirrors, Schlick-weighted glass, Russian roulette
/// by the surface's largest colour component after kRouletteDepth bounces, glass splitting up to
/// kGlassSplitDepth), with the same expectation but computed without recursion: glass branches
/// wait on a small fixed-size stack, and a path ends as soon as its throughput is exactly zero
/// (smallpt keeps bouncing after hitting a black surface such as the light). Allocates nothing.
///
/// This is the reference the packet integrator (packet_integrator.hpp) is tested against, bit for bit.
Vec3 radiance(const Scene& scene, const Ray& ray, PathSampler& sampler);

/// radiance(), adding the number of rays it intersected with the scene to `rays`.
Vec3 radiance(const Scene& scene, const Ray& ray, PathSampler& sampler, std::uint64_t& rays);

}  // namespace pt
