#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pt/camera.hpp>
#include <pt/integrator.hpp>
#include <pt/light_sampling.hpp>
#include <pt/nee_integrator.hpp>
#include <pt/scene.hpp>

namespace {

/// Running mean and standard error of independent samples of one channel.
struct Stats {
    double n = 0.0;
    double sum = 0.0;
    double sum2 = 0.0;

    void add(double v) {
        n += 1.0;
        sum += v;
        sum2 += v * v;
    }
    double mean() const { return sum / n; }
    double se() const { return std::sqrt((sum2 / n - mean() * mean()) / (n - 1.0)); }
};

bool finite(const pt::Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Red-channel statistics of `samples` NEE estimates along `ray` (all samples must be finite).
Stats nee_stats(const pt::Scene& scene, const pt::Ray& ray, int samples, std::uint32_t stream = 0) {
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    Stats stats;
    std::uint64_t rays = 0;
    for (int s = 0; s < samples; ++s) {
        pt::PathSampler sampler({stream, 1, 0, static_cast<std::uint32_t>(s)});
        const pt::Vec3 l = pt::radiance_nee(scene, emitters, ray, sampler, rays);
        EXPECT_TRUE(finite(l)) << "sample " << s;
        stats.add(l.x);
    }
    return stats;
}

/// Red-channel statistics of `samples` plain path-tracing estimates along `ray`.
Stats path_stats(const pt::Scene& scene, const pt::Ray& ray, int samples) {
    Stats stats;
    for (int s = 0; s < samples; ++s) {
        pt::PathSampler sampler({0, 2, 0, static_cast<std::uint32_t>(s)});
        stats.add(pt::radiance(scene, ray, sampler).x);
    }
    return stats;
}

/// Asserts two estimates of the same value agree to within `sigmas` combined standard errors.
void expect_agree(const Stats& a, const Stats& b, double sigmas, const std::string& what) {
    const double se = std::sqrt(a.se() * a.se() + b.se() * b.se());
    EXPECT_LT(std::fabs(a.mean() - b.mean()), sigmas * se)
        << what << ": " << a.mean() << " +- " << a.se() << " vs " << b.mean() << " +- " << b.se();
}

/// A closed diffuse sphere of radius 50 at the origin that emits 0.4 and reflects 0.6: inside it the
/// radiance is 0.4 / (1 - 0.6) = 1 everywhere (the "furnace" test, as in integrator_test.cpp).
pt::Scene furnace() {
    pt::Scene scene;
    scene.spheres = {{50.0, {0.0, 0.0, 0.0}, {0.4, 0.4, 0.4}, {0.6, 0.6, 0.6}, pt::Material::diffuse}};
    scene.camera = {{0.0, 0.0, -140.0}, {0.0, 0.0, 1.0}};  // rays start at the centre
    return scene;
}

TEST(NeeIntegratorTest, furnace_is_unbiased_although_nee_never_samples_the_wall_it_stands_on) {
    // Every vertex lies on the only emitter, which NEE skips: the wall's own light must then be
    // counted by the bounced rays, or the furnace would read 0.4.
    const Stats l = nee_stats(furnace(), {{0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}}, 20000);
    EXPECT_NEAR(l.mean(), 1.0, 4.0 * l.se() + 1e-3);
}

TEST(NeeIntegratorTest, furnace_with_a_second_emitter_partly_outside_the_wall_is_unbiased) {
    // A ball that emits 0.4 and reflects 0.6 as the wall does, poking 12 out of the furnace: the
    // radiance inside is still 1 everywhere. NEE samples the ball from the wall through its wall
    // cap (the part inside the furnace), and the furnace from the ball through the whole sphere,
    // occluded in part by the ball; shining straight at the ball also checks the mirror and glass
    // branches of count_emission through a white glass and a white mirror ball.
    for (const bool with_balls : {false, true}) {
        pt::Scene scene = furnace();
        scene.spheres.push_back(
            {10.0, {0.0, 0.0, 52.0}, {0.4, 0.4, 0.4}, {0.6, 0.6, 0.6}, pt::Material::diffuse});
        if (with_balls) {
            scene.spheres.push_back({8.0, {0.0, 20.0, 20.0}, {}, {1.0, 1.0, 1.0}, pt::Material::glass});
            scene.spheres.push_back({8.0, {0.0, -20.0, 20.0}, {}, {1.0, 1.0, 1.0}, pt::Material::specular});
        }
        const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
        ASSERT_EQ(emitters.size(), 2u);
        ASSERT_FALSE(emitters[0].wall_cap);
        ASSERT_TRUE(emitters[1].wall_cap);
        for (const pt::Vec3& d :
             {pt::Vec3{0.0, 0.0, 1.0}, pt::Vec3{0.0, 0.6, 0.8}, pt::Vec3{0.3, -0.1, -1.0}}) {
            const Stats l = nee_stats(scene, {{0.0, 0.0, 0.0}, pt::normalize(d)}, 20000);
            EXPECT_NEAR(l.mean(), 1.0, 4.0 * l.se() + 1e-3) << with_balls << " " << d.x << " " << d.y;
        }
    }
}

TEST(NeeIntegratorTest, direct_light_from_a_sphere_overhead_matches_the_closed_form) {
    // A point with albedo 0.5 under a sphere of radius R = 2, emission 10, at distance d = 10 overhead
    // reflects 0.5 * 10 * (R/d)^2 = 0.2 (irradiance pi Le (R/d)^2), all of it found by NEE: the
    // bounced rays escape or hit the (black) light, whose emission they no longer count.
    pt::Scene scene;
    scene.spheres = {{1e4, {0.0, -1e4, 0.0}, {}, {0.5, 0.5, 0.5}, pt::Material::diffuse},
                     {2.0, {0.0, 10.0, 0.0}, {10.0, 10.0, 10.0}, {}, pt::Material::diffuse}};
    scene.camera = {{0.0, 5.0, -140.0}, {0.0, 0.0, 1.0}};
    const pt::Ray down{{0.0, 1.0, 0.0}, {0.0, -1.0, 0.0}};
    const Stats nee = nee_stats(scene, down, 20000);
    EXPECT_NEAR(nee.mean(), 0.2, 4.0 * nee.se());
    const Stats path = path_stats(scene, down, 100000);
    expect_agree(nee, path, 4.5, "path");
    // Hitting the light by chance 4% of the time is far noisier than sampling it: per sample, the
    // standard deviations are ~0.14 against ~1.
    EXPECT_LT(nee.se() * std::sqrt(nee.n), 0.25 * path.se() * std::sqrt(path.n));
}

TEST(NeeIntegratorTest, an_occluder_blocks_the_shadow_rays) {
    pt::Scene scene;
    scene.spheres = {{1e4, {0.0, -1e4, 0.0}, {}, {0.5, 0.5, 0.5}, pt::Material::diffuse},
                     {2.0, {0.0, 10.0, 0.0}, {10.0, 10.0, 10.0}, {}, pt::Material::diffuse}};
    scene.camera = {{0.0, 5.0, -140.0}, {0.0, 0.0, 1.0}};
    const pt::Ray down{{0.0, 1.0, 0.0}, {0.0, -1.0, 0.0}};
    // A black ball between floor and light, wider in angle than the light (asin 1.2/5 > asin 2/10).
    pt::Scene blocked = scene;
    blocked.spheres.push_back({1.2, {0.0, 5.0, 0.0}, {}, {}, pt::Material::diffuse});
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    int lit = 0;
    for (std::uint32_t s = 0; s < 1000; ++s) {
        std::uint64_t rays = 0;
        pt::PathSampler open_sampler({0, 0, 0, s});
        const pt::Vec3 open = pt::radiance_nee(scene, emitters, down, open_sampler, rays);
        lit += open.x > 0.0 ? 1 : 0;
        // Camera ray, shadow ray, bounced ray (which escapes or ends on the black light).
        EXPECT_EQ(rays, 3u);
        EXPECT_EQ(open_sampler.dimension(), 4u);  // two for the light, two for the bounce

        rays = 0;
        pt::PathSampler blocked_sampler({0, 0, 0, s});
        EXPECT_EQ(pt::radiance_nee(blocked, emitters, down, blocked_sampler, rays), pt::Vec3{});
        EXPECT_EQ(rays, 3u);  // the bounced ray escapes or ends on the black ball
    }
    EXPECT_EQ(lit, 1000);
}

TEST(NeeIntegratorTest, a_rejected_light_still_draws_its_two_numbers) {
    // A second light buried below the floor is rejected without a shadow ray; it takes its two
    // numbers all the same, and the first light's sample and value are unchanged.
    pt::Scene scene;
    scene.spheres = {{1e4, {0.0, -1e4, 0.0}, {}, {0.5, 0.5, 0.5}, pt::Material::diffuse},
                     {2.0, {0.0, 10.0, 0.0}, {10.0, 10.0, 10.0}, {}, pt::Material::diffuse}};
    scene.camera = {{0.0, 5.0, -140.0}, {0.0, 0.0, 1.0}};
    pt::Scene buried = scene;
    buried.spheres.push_back({1.0, {0.0, -20.0, 0.0}, {5.0, 5.0, 5.0}, {}, pt::Material::diffuse});
    const std::vector<pt::Emitter> one = pt::find_emitters(scene);
    const std::vector<pt::Emitter> two = pt::find_emitters(buried);
    ASSERT_EQ(two.size(), 2u);
    const pt::Ray down{{0.0, 1.0, 0.0}, {0.0, -1.0, 0.0}};
    for (std::uint32_t s = 0; s < 100; ++s) {
        std::uint64_t rays_one = 0;
        std::uint64_t rays_two = 0;
        pt::PathSampler a({0, 0, 0, s});
        pt::PathSampler b({0, 0, 0, s});
        EXPECT_EQ(pt::radiance_nee(scene, one, down, a, rays_one),
                  pt::radiance_nee(buried, two, down, b, rays_two));
        EXPECT_EQ(a.dimension(), 4u);
        EXPECT_EQ(b.dimension(), 6u);
        EXPECT_EQ(rays_one, rays_two);
    }
}

TEST(NeeIntegratorTest, a_surface_facing_away_from_the_light_gets_nothing) {
    const pt::Vec3 grey{0.5, 0.5, 0.5};
    const pt::Vec3 bright{10.0, 10.0, 10.0};
    // The inside of a closed wall with the light outside above: the shadow rays from the top of
    // the wall would point out through it, and a ray leaving a surface ignores that surface (the
    // hit at t ~ 0), so only the test of the cosine at x keeps the light behind the wall out.
    pt::Scene walled;
    walled.spheres = {{100.0, {0.0, 0.0, 0.0}, {}, grey, pt::Material::diffuse},
                      {5.0, {0.0, 110.0, 0.0}, bright, {}, pt::Material::diffuse}};
    walled.camera = {{0.0, -140.0, 0.0}, {0.0, 1.0, 0.0}};
    // The underside of a ball with the light above it.
    pt::Scene ball;
    ball.spheres = {{1.0, {0.0, 0.0, 0.0}, {}, grey, pt::Material::diffuse},
                    {2.0, {0.0, 10.0, 0.0}, bright, {}, pt::Material::diffuse}};
    ball.camera = {{0.0, -145.0, 0.0}, {0.0, 1.0, 0.0}};
    for (const pt::Scene* scene : {&walled, &ball}) {
        const std::vector<pt::Emitter> emitters = pt::find_emitters(*scene);
        ASSERT_EQ(emitters.size(), 1u);
        const pt::Ray up{{0.0, scene == &walled ? 0.0 : -5.0, 0.0}, {0.0, 1.0, 0.0}};
        for (std::uint32_t s = 0; s < 2000; ++s) {
            std::uint64_t rays = 0;
            pt::PathSampler sampler({0, 0, 0, s});
            ASSERT_EQ(pt::radiance_nee(*scene, emitters, up, sampler, rays), pt::Vec3{})
                << (scene == &walled ? "walled" : "ball") << ", sample " << s;
        }
    }
}

TEST(NeeIntegratorTest, inside_the_light_sphere_radiance_is_finite_and_right) {
    // The light dips 0.27 into the box; a ray going up from inside that sliver meets the ceiling
    // inside the light sphere, whose whole lower hemisphere is the light's inside: 0.75 * 12 = 9.
    const pt::Scene scene = pt::cornell_box();
    // Area sampling of the cap 0.27 below x is noisy (the 1 / dist^2 near the pole), hence many samples.
    const Stats up = nee_stats(scene, {{50.0, 81.5, 81.6}, {0.0, 1.0, 0.0}}, 200000);
    EXPECT_NEAR(up.mean(), 9.0, 4.0 * up.se() + 1e-6);
    // Looking down or sideways from inside sees the inside of the light: 12, and the path ends.
    for (const pt::Vec3& d : {pt::Vec3{0.0, -1.0, 0.0}, pt::Vec3{1.0, 0.0, 0.0}, pt::Vec3{0.0, -0.01, 1.0}}) {
        const Stats l = nee_stats(scene, {{50.0, 81.5, 81.6}, pt::normalize(d)}, 200);
        EXPECT_EQ(l.mean(), 12.0) << d.x << " " << d.y << " " << d.z;
    }
}

TEST(NeeIntegratorTest, at_the_rim_of_the_light_and_beside_it_nee_agrees_with_path_tracing) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    const pt::SphereCap& cap = *emitters[0].wall_cap;
    const double rim_cos = 1.0 - cap.height / cap.radius;
    const double rim = cap.radius * std::sqrt(1.0 - rim_cos * rim_cos);  // ~17.95 from the axis
    // Vertices right at the circle where the light meets the ceiling, on the light or the ceiling.
    for (const double offset : {-1e-3, -1e-6, 0.0, 1e-9, 1e-6, 1e-3}) {
        const pt::Ray up{{50.0 + rim + offset, 40.0, 81.6}, {0.0, 1.0, 0.0}};
        nee_stats(scene, up, 2000);  // checks every sample is finite
    }
    // Just beside the light, on the ceiling, the light is seen edge-on (the facing cap, ~0.015 high).
    const pt::Ray beside{{50.0 + rim + 0.25, 40.0, 81.6}, {0.0, 1.0, 0.0}};
    expect_agree(nee_stats(scene, beside, 20000), path_stats(scene, beside, 200000), 4.5, "beside the light");
}

TEST(NeeIntegratorTest, same_sample_same_radiance) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    const pt::Ray ray{{50.0, 40.0, 150.0}, pt::normalize(pt::Vec3{0.3, -0.6, -1.0})};
    for (std::uint32_t s = 0; s < 50; ++s) {
        std::uint64_t rays_a = 0;
        std::uint64_t rays_b = 0;
        pt::PathSampler a({7, 9, 2, s});
        pt::PathSampler b({7, 9, 2, s});
        EXPECT_EQ(pt::radiance_nee(scene, emitters, ray, a, rays_a),
                  pt::radiance_nee(scene, emitters, ray, b, rays_b));
        EXPECT_EQ(a.dimension(), b.dimension());
        EXPECT_EQ(rays_a, rays_b);
    }
}

// The acceptance test: NEE and plain path tracing render the same Cornell box image on average.
// =============================================================================================

constexpr int kWidth = 64;
constexpr int kHeight = 48;
constexpr int kBlocksX = 4;  // blocks of 16 x 12 pixels
constexpr int kBlocksY = 4;
constexpr int kNeeSpp = 4096;
constexpr int kPathSpp = 16384;

/// Sums over the pixels of an image region, for one estimator: sample count, sum of the samples,
/// and the variance terms of the mean. Pixels are strata with fixed sample counts n_p, so the
/// variance of the region's mean is sum_p n_p v_p / N^2 with v_p each pixel's sample variance.
struct Moments {
    double samples = 0.0;
    double pixels = 0.0;
    pt::Vec3 sum;
    pt::Vec3 weighted_variance;  // sum_p n_p v_p
    pt::Vec3 squared_deviation;  // sum_p sum_i (L_i - mean_p)^2

    void add(const Moments& o) {
        samples += o.samples;
        pixels += o.pixels;
        sum += o.sum;
        weighted_variance += o.weighted_variance;
        squared_deviation += o.squared_deviation;
    }
    pt::Vec3 mean() const { return sum * (1.0 / samples); }
    /// Variance of mean().
    pt::Vec3 mean_variance() const { return weighted_variance * (1.0 / (samples * samples)); }
    /// Variance of one sample about its pixel's mean.
    pt::Vec3 sample_variance() const { return squared_deviation * (1.0 / (samples - pixels)); }
};

/// What one image row contributes, per block column and estimator.
struct RowTally {
    std::array<Moments, kBlocksX> nee;
    std::array<Moments, kBlocksX> path;
    std::uint64_t bad_samples = 0;  // NaN, infinite or negative
    std::uint64_t nee_rays = 0;
};

/// Moments of pixel (x, y) with `spp` samples, taken as render.cpp takes them (2x2 sub-pixels,
/// SampleKey {x, y, sub-pixel, s}, the camera jitter first), of the unclamped `estimate`.
template <class Estimate>
Moments pixel_moments(const pt::Camera& camera, int x, int y, int spp, std::uint64_t& bad,
                      Estimate&& estimate) {
    pt::Vec3 sum;
    pt::Vec3 sum2;
    for (int sy = 0; sy < 2; ++sy) {
        for (int sx = 0; sx < 2; ++sx) {
            for (int s = 0; s < spp / 4; ++s) {
                pt::PathSampler sampler({static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y),
                                         static_cast<std::uint32_t>(2 * sy + sx),
                                         static_cast<std::uint32_t>(s)});
                const double u1 = sampler.next();
                const double u2 = sampler.next();
                const pt::Vec3 l = estimate(camera.primary_ray(x, y, sx, sy, u1, u2), sampler);
                if (!finite(l) || l.x < 0.0 || l.y < 0.0 || l.z < 0.0) {
                    ++bad;
                }
                sum += l;
                sum2 += l * l;
            }
        }
    }
    const double n = spp;
    const pt::Vec3 deviation = sum2 + sum * sum * (-1.0 / n);  // sum of squares about the pixel mean
    return {n, 1.0, sum, deviation * (n / (n - 1.0)), deviation};
}

double component(const pt::Vec3& v, int c) { return c == 0 ? v.x : c == 1 ? v.y : v.z; }

TEST(NeeIntegratorTest, nee_and_path_tracing_agree_on_the_cornell_box_image) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    const pt::Camera camera(scene.camera, kWidth, kHeight);

    // Rows in parallel, each summed in a fixed order into its own slot, and the slots combined in
    // row order afterwards: the result does not depend on the number of threads.
    std::vector<RowTally> rows(kHeight);
#pragma omp parallel for schedule(dynamic, 1)
    for (int y = 0; y < kHeight; ++y) {
        RowTally& row = rows[static_cast<std::size_t>(y)];
        for (int x = 0; x < kWidth; ++x) {
            const auto bx = static_cast<std::size_t>(x / (kWidth / kBlocksX));
            row.nee[bx].add(pixel_moments(
                camera, x, y, kNeeSpp, row.bad_samples, [&](const pt::Ray& ray, pt::PathSampler& sampler) {
                    return pt::radiance_nee(scene, emitters, ray, sampler, row.nee_rays);
                }));
            row.path[bx].add(pixel_moments(camera, x, y, kPathSpp, row.bad_samples,
                                           [&](const pt::Ray& ray, pt::PathSampler& sampler) {
                                               return pt::radiance(scene, ray, sampler);
                                           }));
        }
    }

    // Blocks 0..15 (block row by = camera y / 12, 0 at the bottom), then 16 for the whole image.
    std::array<Moments, kBlocksX * kBlocksY + 1> nee{};
    std::array<Moments, kBlocksX * kBlocksY + 1> path{};
    std::uint64_t bad = 0;
    std::uint64_t nee_rays = 0;
    for (int y = 0; y < kHeight; ++y) {
        const RowTally& row = rows[static_cast<std::size_t>(y)];
        for (std::size_t bx = 0; bx < kBlocksX; ++bx) {
            const std::size_t block = static_cast<std::size_t>(y / (kHeight / kBlocksY)) * kBlocksX + bx;
            nee[block].add(row.nee[bx]);
            path[block].add(row.path[bx]);
        }
        bad += row.bad_samples;
        nee_rays += row.nee_rays;
    }
    for (std::size_t b = 0; b + 1 < nee.size(); ++b) {
        nee.back().add(nee[b]);
        path.back().add(path[b]);
    }

    EXPECT_EQ(bad, 0u) << "samples that are NaN, infinite or negative";
    std::printf("NEE: %.2f rays per camera sample\n", static_cast<double>(nee_rays) / nee.back().samples);
    std::printf("block  channel  mean nee   mean path  z       var nee/path\n");
    double worst_z = 0.0;
    for (std::size_t b = 0; b < nee.size(); ++b) {
        for (int c = 0; c < 3; ++c) {
            const double mn = component(nee[b].mean(), c);
            const double mp = component(path[b].mean(), c);
            const double se =
                std::sqrt(component(nee[b].mean_variance(), c) + component(path[b].mean_variance(), c));
            const double z = (mn - mp) / se;
            const double ratio =
                component(nee[b].sample_variance(), c) / component(path[b].sample_variance(), c);
            worst_z = std::fabs(z) > worst_z ? std::fabs(z) : worst_z;
            std::printf("%-6s %-8c %-10.6f %-10.6f %-7.3f %.4f\n",
                        b + 1 == nee.size() ? "all" : std::to_string(b).c_str(), "rgb"[c], mn, mp, z, ratio);
            EXPECT_LT(std::fabs(z), 4.5)
                << "block " << b << " channel "
                << "rgb"[c] << ": nee " << mn << " path " << mp << " combined standard error " << se;
        }
    }
    std::printf("largest |z|: %.3f\n", worst_z);
    // Less noise per sample over the whole image: about 0.3 of path tracing's variance (0.05 to 0.4 in
    // most blocks; near 0.8 where the camera sees the light itself, whose edge both estimators share).
    for (int c = 0; c < 3; ++c) {
        EXPECT_LT(component(nee.back().sample_variance(), c),
                  0.5 * component(path.back().sample_variance(), c))
            << "channel "
            << "rgb"[c];
    }
}

}  // namespace
