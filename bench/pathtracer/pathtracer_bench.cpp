// Microbenchmarks of the renderer core. The whole-image comparison with smallpt, per kernel and
// instruction-set level, is bench/scripts/renderer_speed.py (docs/BENCHMARKS.md, "Renderer speed").

#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>
#include <pt/camera.hpp>
#include <pt/integrator.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>
#include <pt/scene.hpp>

namespace {

// Functions in snake_case (STYLE.md), registered under Google Benchmark's BM_<Component>_<What> names.

/// Primary rays of a 64x48 image: a realistic mix of walls, balls and light.
std::vector<pt::Ray> camera_rays(const pt::Scene& scene) {
    const pt::Camera camera(scene.camera, 64, 48);
    std::vector<pt::Ray> rays;
    for (int y = 0; y < 48; ++y) {
        for (int x = 0; x < 64; ++x) {
            rays.push_back(camera.primary_ray(x, y, 0, 0, 0.3, 0.7));
        }
    }
    return rays;
}

void scene_intersect(benchmark::State& state) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Ray> rays = camera_rays(scene);
    std::size_t i = 0;
    for (auto _ : state) {
        pt::Hit hit;
        benchmark::DoNotOptimize(scene.intersect(rays[i], hit));
        benchmark::DoNotOptimize(hit);
        i = i + 1 == rays.size() ? 0 : i + 1;
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(scene_intersect)->Name("BM_Scene_Intersect");

void integrator_path_sample(benchmark::State& state) {
    // One camera sample of a pixel: random numbers, primary ray and the whole path (with branches).
    const pt::Scene scene = pt::cornell_box();
    const pt::Camera camera(scene.camera, 256, 192);
    std::uint32_t n = 0;
    for (auto _ : state) {
        const std::uint32_t x = n % 256;
        const std::uint32_t y = (n / 256) % 192;
        pt::PathSampler sampler({x, y, n % 4, n / (256 * 192)});
        const double u1 = sampler.next();
        const double u2 = sampler.next();
        const pt::Ray ray = camera.primary_ray(static_cast<int>(x), static_cast<int>(y), 0, 0, u1, u2);
        benchmark::DoNotOptimize(pt::radiance(scene, ray, sampler));
        ++n;
    }
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(integrator_path_sample)->Name("BM_Integrator_PathSample");

/// The whole 256x192 image at 64 spp on one thread, with kernel and integrator `Args`: samples and
/// rays per second.
void render_256x192_64spp(benchmark::State& state, pt::Kernel kernel, pt::Integrator integrator) {
    const pt::Scene scene = pt::cornell_box();
    pt::RenderSettings settings{256, 192, 64};
    settings.kernel = kernel;
    settings.integrator = integrator;
    pt::RenderCounts counts;
    for (auto _ : state) {
        pt::Framebuffer image = pt::render(scene, settings, 1, counts);
        benchmark::DoNotOptimize(image.data());
    }
    state.counters["samples_per_s"] =
        benchmark::Counter(static_cast<double>(counts.samples), benchmark::Counter::kIsRate);
    state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(counts.rays), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(render_256x192_64spp, packet_path, pt::Kernel::packet, pt::Integrator::path)
    ->Name("BM_Render_256x192_64spp/packet/path")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(render_256x192_64spp, scalar_path, pt::Kernel::scalar, pt::Integrator::path)
    ->Name("BM_Render_256x192_64spp/scalar/path")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(render_256x192_64spp, packet_nee, pt::Kernel::packet, pt::Integrator::nee)
    ->Name("BM_Render_256x192_64spp/packet/nee")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
