#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include <pt/camera.hpp>
#include <pt/error.hpp>
#include <pt/integrator.hpp>
#include <pt/light_sampling.hpp>
#include <pt/nee_integrator.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>

namespace pt {
namespace {

double clamp01(double v) { return v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v; }

/// Pixel (`x`, `y`) in camera coordinates (y = 0 at the bottom), smallpt's way: 2x2 sub-pixels, each
/// the clamped mean of `samples` tent-filtered paths, averaged.
template <class Estimator>
Vec3 render_pixel(const Estimator& estimate, const Camera& camera, int x, int y, int samples, int frame,
                  RenderCounts& counts) {
    Vec3 pixel;
    const double weight = 1.0 / samples;
    for (int sy = 0; sy < 2; ++sy) {
        for (int sx = 0; sx < 2; ++sx) {
            Vec3 sum;
            for (int s = 0; s < samples; ++s) {
                PathSampler sampler({static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y),
                                     static_cast<std::uint32_t>(2 * sy + sx), static_cast<std::uint32_t>(s),
                                     static_cast<std::uint32_t>(frame)});
                const double u1 = sampler.next();
                const double u2 = sampler.next();
                sum += estimate(camera.primary_ray(x, y, sx, sy, u1, u2), sampler, counts.rays) * weight;
            }
            // Clamping each sub-pixel before averaging is smallpt's (biased but bounded) choice.
            pixel += Vec3{clamp01(sum.x), clamp01(sum.y), clamp01(sum.z)} * 0.25;
        }
    }
    counts.samples += static_cast<std::uint64_t>(4 * samples);
    return pixel;
}

/// Renders pixels first_x.. of framebuffer row `row` into `out`; arguments already validated.
void render_pixels_unchecked(const Scene& scene, const Camera& camera, const RenderSettings& settings,
                             int row, int first_x, std::span<Vec3> out, RenderCounts& counts) {
    const int camera_y = settings.height - 1 - row;  // framebuffer row 0 is the top, camera row 0 the bottom
    const int samples = settings.spp / 4;
    if (settings.kernel == Kernel::packet) {
        render_pixels_packet(scene, camera, settings.integrator, camera_y, first_x, samples, out, counts,
                             kDefaultPacketWindow, static_cast<std::uint32_t>(settings.frame));
        return;
    }
    if (settings.integrator == Integrator::nee) {
        const std::vector<Emitter> emitters = find_emitters(scene);
        const auto nee = [&](const Ray& ray, PathSampler& sampler, std::uint64_t& rays) {
            return radiance_nee(scene, emitters, ray, sampler, rays);
        };
        for (std::size_t i = 0; i < out.size(); ++i) {
            out[i] = render_pixel(nee, camera, first_x + static_cast<int>(i), camera_y, samples,
                                  settings.frame, counts);
        }
        return;
    }
    const auto path = [&](const Ray& ray, PathSampler& sampler, std::uint64_t& rays) {
        return radiance(scene, ray, sampler, rays);
    };
    for (std::size_t i = 0; i < out.size(); ++i) {
        out[i] = render_pixel(path, camera, first_x + static_cast<int>(i), camera_y, samples, settings.frame,
                              counts);
    }
}

/// Renders framebuffer row `row` into `out` (width pixels); arguments already validated.
void render_row_unchecked(const Scene& scene, const Camera& camera, const RenderSettings& settings, int row,
                          std::span<Vec3> out, RenderCounts& counts) {
    render_pixels_unchecked(scene, camera, settings, row, 0, out, counts);
}

/// The renderer draws spheres where they are; an animated scene must be posed for its frame first.
void check_still(const Scene& scene) {
    if (!scene.motions.empty()) {
        throw SettingsError("The scene has moving spheres; pose it for a frame with scene_at_frame() first.");
    }
}

void check_row(const RenderSettings& settings, int row) {
    if (row < 0 || row >= settings.height) {
        throw SettingsError("Row " + std::to_string(row) + " is outside an image of height " +
                            std::to_string(settings.height) + ".");
    }
}

}  // namespace

void validate(const RenderSettings& settings) {
    const auto check_side = [](int value, const char* name) {
        if (value < 1 || value > kMaxImageSide) {
            throw SettingsError("The image " + std::string(name) + " must be between 1 and " +
                                std::to_string(kMaxImageSide) + " pixels, not " + std::to_string(value) +
                                ".");
        }
    };
    check_side(settings.width, "width");
    check_side(settings.height, "height");
    if (settings.spp < 4) {
        throw SettingsError("The number of samples per pixel must be at least 4, not " +
                            std::to_string(settings.spp) + ".");
    }
    if (settings.frame < 0 || settings.frame >= kMaxFrames) {
        throw SettingsError("The frame must be between 0 and " + std::to_string(kMaxFrames - 1) + ", not " +
                            std::to_string(settings.frame) + ".");
    }
}

void render_row(const Scene& scene, const RenderSettings& settings, int row, std::span<Vec3> out) {
    validate(settings);
    check_still(scene);
    check_row(settings, row);
    if (out.size() != static_cast<std::size_t>(settings.width)) {
        throw SettingsError("The output row holds " + std::to_string(out.size()) +
                            " pixels but the image is " + std::to_string(settings.width) + " wide.");
    }
    RenderCounts counts;
    render_row_unchecked(scene, Camera(scene.camera, settings.width, settings.height), settings, row, out,
                         counts);
}

void render_pixels(const Scene& scene, const RenderSettings& settings, int row, int first_x,
                   std::span<Vec3> out) {
    RenderCounts counts;
    render_pixels(scene, settings, row, first_x, out, counts);
}

void render_pixels(const Scene& scene, const RenderSettings& settings, int row, int first_x,
                   std::span<Vec3> out, RenderCounts& counts) {
    validate(settings);
    check_still(scene);
    check_row(settings, row);
    if (first_x < 0 ||
        static_cast<std::size_t>(first_x) + out.size() > static_cast<std::size_t>(settings.width)) {
        throw SettingsError("Pixels " + std::to_string(first_x) + ".." +
                            std::to_string(static_cast<std::size_t>(first_x) + out.size()) +
                            " are outside a row of width " + std::to_string(settings.width) + ".");
    }
    render_pixels_unchecked(scene, Camera(scene.camera, settings.width, settings.height), settings, row,
                            first_x, out, counts);
}

void render_rows(const Scene& scene, const RenderSettings& settings, std::span<const int> rows,
                 Framebuffer& framebuffer, int threads) {
    RenderCounts counts;
    render_rows(scene, settings, rows, framebuffer, threads, counts);
}

void render_rows(const Scene& scene, const RenderSettings& settings, std::span<const int> rows,
                 Framebuffer& framebuffer, int threads, RenderCounts& counts) {
    validate(settings);
    check_still(scene);
    if (framebuffer.width() != settings.width || framebuffer.height() != settings.height) {
        throw SettingsError("The framebuffer is " + std::to_string(framebuffer.width()) + "x" +
                            std::to_string(framebuffer.height()) + " but the settings ask for " +
                            std::to_string(settings.width) + "x" + std::to_string(settings.height) + ".");
    }
    if (threads < 1) {
        throw SettingsError("The number of threads must be at least 1, not " + std::to_string(threads) + ".");
    }
    // Each row once: two threads writing the same row would race (if harmlessly, with equal values).
    std::vector<bool> listed(static_cast<std::size_t>(settings.height), false);
    for (const int row : rows) {
        check_row(settings, row);
        if (listed[static_cast<std::size_t>(row)]) {
            throw SettingsError("Row " + std::to_string(row) + " is listed more than once.");
        }
        listed[static_cast<std::size_t>(row)] = true;
    }
    // Everything is checked up front: an exception must not escape the parallel region.
    const Camera camera(scene.camera, settings.width, settings.height);
    const auto count = static_cast<std::ptrdiff_t>(rows.size());
    // Rows cost very different amounts (the glass ball, the light), hence dynamic scheduling. Counts
    // are integers, so summing them in any order gives the same total.
    std::uint64_t samples = 0;
    std::uint64_t rays = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) reduction(+ : samples, rays)
    for (std::ptrdiff_t i = 0; i < count; ++i) {
        const int row = rows[static_cast<std::size_t>(i)];
        RenderCounts row_counts;
        render_row_unchecked(scene, camera, settings, row, framebuffer.row(row), row_counts);
        samples += row_counts.samples;
        rays += row_counts.rays;
    }
    counts += RenderCounts{samples, rays};
}

Framebuffer render(const Scene& scene, const RenderSettings& settings, int threads) {
    RenderCounts counts;
    return render(scene, settings, threads, counts);
}

Framebuffer render(const Scene& scene, const RenderSettings& settings, int threads, RenderCounts& counts) {
    validate(settings);
    Framebuffer framebuffer(settings.width, settings.height);
    std::vector<int> rows(static_cast<std::size_t>(settings.height));
    std::iota(rows.begin(), rows.end(), 0);
    render_rows(scene, settings, rows, framebuffer, threads, counts);
    return framebuffer;
}

}  // namespace pt
