#pragma once

#include <span>

#include <pt/framebuffer.hpp>
#include <pt/packet_integrator.hpp>
#include <pt/scene.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// Largest accepted width or height (keeps pixel coordinates, sizes and PNG dimensions far from overflow).
inline constexpr int kMaxImageSide = 16384;

/// How the path-tracing estimator is computed; both give the same bits.
enum class Kernel {
    packet,  ///< Several paths at once, one per SIMD lane (packet_integrator.hpp); the fast default.
    scalar,  ///< One path at a time (radiance() in integrator.hpp); the reference, kept for comparison.
};

/// What to render.
struct RenderSettings {
    int width = 1024;  ///< Image width in pixels, 1..kMaxImageSide.
    int height = 768;  ///< Image height in pixels, 1..kMaxImageSide.
    int spp = 64;      ///< Samples per pixel, at least 4; as in smallpt each of the 2x2 sub-pixels
                       ///< gets spp / 4 samples, so spp is effectively rounded down to a multiple of 4.
    Integrator integrator = Integrator::path;  ///< The estimator; `nee` converges to the same image faster.
    Kernel kernel = Kernel::packet;            ///< How paths are traced; changes the speed, never a bit.
    /// The animation frame, 0..kMaxFrames-1 (0 for a still image). It keys the random numbers
    /// (sampler.hpp), so that frames have noise of their own; where things are at that frame is the
    /// scene's business (scene_at_frame() in motion.hpp poses it before it is rendered).
    int frame = 0;
};

/// Throws pt::SettingsError (one sentence naming the bad value) unless `settings` can be rendered.
void validate(const RenderSettings& settings);

/// The samples per pixel actually taken: spp rounded down to a multiple of 4.
constexpr int effective_spp(const RenderSettings& settings) { return settings.spp / 4 * 4; }

/// Renders framebuffer row `row` (0 = top of the image) into `out`, which must hold exactly
/// `settings.width` pixels.
///
/// A pure function of its arguments: thread-safe, allocation-free, and bit-identical however often,
/// in whatever order and on whatever thread or process it is called (see the sampler's determinism
/// contract). Throws pt::SettingsError for invalid settings, a row out of range or a wrong-sized `out`,
/// and for a scene with motions (pose it with scene_at_frame() first; so do the functions below).
void render_row(const Scene& scene, const RenderSettings& settings, int row, std::span<Vec3> out);

/// Renders the out.size() pixels first_x, first_x+1, ... of framebuffer row `row` into `out`: the same
/// bits render_row() gives those pixels. Lets several threads share one row. Throws pt::SettingsError
/// for invalid settings or pixels outside the row.
void render_pixels(const Scene& scene, const RenderSettings& settings, int row, int first_x,
                   std::span<Vec3> out);

/// render_pixels(), adding the samples and rays it traced to `counts`.
void render_pixels(const Scene& scene, const RenderSettings& settings, int row, int first_x,
                   std::span<Vec3> out, RenderCounts& counts);

/// Renders the rows listed in `rows`, in that order, into `framebuffer` using `threads` OpenMP threads
/// (dynamic scheduling, one row at a time). Rows not listed are left untouched. Throws
/// pt::SettingsError, before rendering anything, unless `framebuffer` is settings.width x
/// settings.height, `threads` >= 1 and every row is in range and listed at most once.
void render_rows(const Scene& scene, const RenderSettings& settings, std::span<const int> rows,
                 Framebuffer& framebuffer, int threads);

/// render_rows(), adding the samples and rays it traced (on all threads) to `counts`.
void render_rows(const Scene& scene, const RenderSettings& settings, std::span<const int> rows,
                 Framebuffer& framebuffer, int threads, RenderCounts& counts);

/// Renders the whole image with `threads` (>= 1) OpenMP threads, rows handed out dynamically.
Framebuffer render(const Scene& scene, const RenderSettings& settings, int threads);

/// render(), adding the samples and rays it traced to `counts`.
Framebuffer render(const Scene& scene, const RenderSettings& settings, int threads, RenderCounts& counts);

}  // namespace pt
