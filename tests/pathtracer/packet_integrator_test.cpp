#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pt/error.hpp>
#include <pt/lane_sampler.hpp>
#include <pt/lanes.hpp>
#include <pt/packet_integrator.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>
#include <pt/scene_file.hpp>

#ifndef PT_SCENES_DIR
#error "PT_SCENES_DIR must name pathtracer/scenes"
#endif

namespace {

// The packet integrator must give the scalar reference's bits: every test renders the same pixels both
// ways and compares them exactly, with the samples and rays each traced.

struct Rendered {
    std::vector<pt::Vec3> pixels;
    pt::RenderCounts counts;
};

Rendered render_span(const pt::Scene& scene, pt::RenderSettings settings, pt::Kernel kernel, int row,
                     int first_x, int count) {
    settings.kernel = kernel;
    Rendered r;
    r.pixels.resize(static_cast<std::size_t>(count));
    pt::render_pixels(scene, settings, row, first_x, r.pixels, r.counts);
    return r;
}

void expect_same_as_scalar(const pt::Scene& scene, pt::RenderSettings settings,
                           pt::Integrator integrator = pt::Integrator::path) {
    settings.integrator = integrator;
    for (int row = 0; row < settings.height; ++row) {
        const Rendered packet = render_span(scene, settings, pt::Kernel::packet, row, 0, settings.width);
        const Rendered scalar = render_span(scene, settings, pt::Kernel::scalar, row, 0, settings.width);
        for (int x = 0; x < settings.width; ++x) {
            const auto i = static_cast<std::size_t>(x);
            ASSERT_EQ(packet.pixels[i], scalar.pixels[i]) << "pixel " << x << " of row " << row;
        }
        ASSERT_EQ(packet.counts.samples, scalar.counts.samples) << "row " << row;
        ASSERT_EQ(packet.counts.rays, scalar.counts.rays) << "row " << row;
    }
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_on_the_cornell_box) {
    expect_same_as_scalar(pt::cornell_box(), {40, 30, 16});
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_with_one_sample_per_subpixel_and_odd_sizes) {
    // spp 4: every lane finishes a pixel's sub-pixel with each sample; 7 and 1 wide rows end mid-packet.
    expect_same_as_scalar(pt::cornell_box(), {7, 5, 4});
    expect_same_as_scalar(pt::cornell_box(), {1, 3, 12});
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_where_glass_splits_paths) {
    // Rows through the glass ball, where paths split into the lanes' branch stacks.
    const pt::Scene scene = pt::cornell_box();
    const pt::RenderSettings settings{64, 48, 32};
    for (const int row : {36, 38, 40}) {
        const Rendered packet = render_span(scene, settings, pt::Kernel::packet, row, 36, 20);
        const Rendered scalar = render_span(scene, settings, pt::Kernel::scalar, row, 36, 20);
        EXPECT_EQ(packet.pixels, scalar.pixels) << "row " << row;
        EXPECT_EQ(packet.counts.rays, scalar.counts.rays) << "row " << row;
        // Splitting makes a sample trace more than one ray per bounce depth: the rows do meet glass.
        EXPECT_GT(scalar.counts.rays, 3 * scalar.counts.samples) << "row " << row;
    }
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_for_paths_far_longer_than_the_rest) {
    // Inside a closed white sphere (albedo 0.9; camera rays start 140 in front of the eye, well inside)
    // paths end only by Russian roulette: lengths vary from a few bounces to over a hundred, so lanes
    // wait on the oldest sample's window.
    pt::Scene scene;
    scene.spheres = {{500.0, {0.0, 0.0, 0.0}, {0.1, 0.2, 0.3}, {0.9, 0.9, 0.9}, pt::Material::diffuse},
                     {30.0, {20.0, 5.0, -200.0}, {}, {0.999, 0.999, 0.999}, pt::Material::glass}};
    scene.camera = {{0.0, 0.0, 0.0}, {0.0, 0.0, -1.0}};
    const pt::RenderSettings settings{9, 6, 64};
    expect_same_as_scalar(scene, settings);
    const Rendered r = render_span(scene, settings, pt::Kernel::packet, 0, 0, 9);
    EXPECT_GT(r.counts.rays, 8 * r.counts.samples);  // mean length 1/(1-0.9) = 10 bounces plus roulette's 5
}

TEST(PacketIntegratorTest, explicit_light_sampling_gives_the_scalar_bits_on_the_cornell_box) {
    expect_same_as_scalar(pt::cornell_box(), {40, 30, 16}, pt::Integrator::nee);
    expect_same_as_scalar(pt::cornell_box(), {7, 5, 4}, pt::Integrator::nee);
}

TEST(PacketIntegratorTest, explicit_light_sampling_gives_the_scalar_bits_with_two_lights_and_one_inside) {
    // Two emitters, one of them a glowing diffuse sphere the camera sits inside (its own emission is
    // counted after its diffuse bounces, see radiance_nee()), the other a small free-standing light:
    // the whole-sphere cap and the facing cap, not the Cornell box's wall cap.
    pt::Scene scene;
    scene.spheres = {{500.0, {0.0, 0.0, 0.0}, {0.2, 0.2, 0.2}, {0.5, 0.6, 0.7}, pt::Material::diffuse},
                     {20.0, {0.0, 40.0, -250.0}, {6.0, 5.0, 4.0}, {0.3, 0.3, 0.3}, pt::Material::diffuse},
                     {30.0, {40.0, -20.0, -220.0}, {}, {0.999, 0.999, 0.999}, pt::Material::glass},
                     {25.0, {-50.0, -20.0, -200.0}, {}, {0.9, 0.9, 0.9}, pt::Material::specular}};
    scene.camera = {{0.0, 0.0, 0.0}, {0.0, 0.0, -1.0}};
    expect_same_as_scalar(scene, {12, 9, 32}, pt::Integrator::nee);
    const Rendered r = render_span(scene, {12, 9, 32, pt::Integrator::nee}, pt::Kernel::packet, 4, 0, 12);
    // Shadow rays: more rays than a path-only render of the same pixels.
    const Rendered path = render_span(scene, {12, 9, 32}, pt::Kernel::packet, 4, 0, 12);
    EXPECT_GT(r.counts.rays, path.counts.rays);
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_when_lanes_must_wait_for_the_oldest_sample) {
    // A window smaller than the lanes leaves lanes idle until the oldest sample is summed, and revives
    // them; a window of one sample runs them one at a time. The bits must not change.
    const pt::Scene scene = pt::cornell_box();
    const pt::RenderSettings settings{23, 5, 8};
    for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
        pt::RenderSettings scalar_settings = settings;
        scalar_settings.integrator = integrator;
        for (int row = 0; row < settings.height; ++row) {
            const Rendered scalar =
                render_span(scene, scalar_settings, pt::Kernel::scalar, row, 0, settings.width);
            for (const std::size_t window :
                 {std::size_t{1}, std::size_t{3}, pt::kLaneCount, pt::kLaneCount + 1}) {
                std::vector<pt::Vec3> pixels(static_cast<std::size_t>(settings.width));
                pt::RenderCounts counts;
                const pt::Camera camera(scene.camera, settings.width, settings.height);
                pt::render_pixels_packet(scene, camera, integrator, settings.height - 1 - row, 0,
                                         settings.spp / 4, pixels, counts, window);
                ASSERT_EQ(pixels, scalar.pixels) << "row " << row << ", window " << window;
                ASSERT_EQ(counts.rays, scalar.counts.rays) << "row " << row << ", window " << window;
            }
        }
    }
    std::vector<pt::Vec3> pixels(3);
    pt::RenderCounts counts;
    EXPECT_THROW(pt::render_pixels_packet(scene, pt::Camera(scene.camera, 3, 1), pt::Integrator::path, 0, 0,
                                          1, pixels, counts, 0),
                 pt::SettingsError);
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_on_the_shapes_scene_with_both_integrators) {
    // Cylinders and triangles (768 of them under the BVH) are intersected lane by lane with the
    // scalar code, after the lanes' sphere test: the bits must be the scalar kernel's.
    const pt::Scene scene = pt::load_scene(std::filesystem::path(PT_SCENES_DIR) / "shapes.json");
    ASSERT_FALSE(scene.bvh.empty());
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_same_as_scalar(scene, {24, 18, 8});
    expect_same_as_scalar(scene, {24, 18, 8}, pt::Integrator::nee);
}

TEST(PacketIntegratorTest, gives_the_scalar_bits_where_shapes_tie_with_spheres_and_each_other) {
    // Inside a glowing sphere: a glass cylinder whose front cap shares its plane with a mirror
    // triangle (exact ties, resolved cylinder first), a diffuse cylinder that reaches into a glass
    // sphere, a small light, and a ring of 40 triangles (the BVH), one of them twice.
    pt::Scene scene;
    scene.spheres = {{500.0, {0.0, 0.0, 0.0}, {0.3, 0.3, 0.3}, {0.6, 0.6, 0.6}, pt::Material::diffuse},
                     {15.0, {0.0, 60.0, -200.0}, {8.0, 8.0, 8.0}, {}, pt::Material::diffuse},
                     {30.0, {-60.0, -20.0, -220.0}, {}, {0.999, 0.999, 0.999}, pt::Material::glass}};
    scene.cylinders = {
        {{20.0, -10.0, -200.0}, {0.0, 0.0, -1.0}, 60.0, 25.0, {0.999, 0.999, 0.999}, pt::Material::glass},
        {{-60.0, -80.0, -220.0}, {0.0, 1.0, 0.0}, 70.0, 12.0, {0.7, 0.3, 0.2}, pt::Material::diffuse}};
    scene.triangles = {pt::make_triangle({0.0, -40.0, -200.0}, {60.0, -40.0, -200.0}, {30.0, 30.0, -200.0},
                                         {0.9, 0.9, 0.9}, pt::Material::specular)};
    for (int k = 0; k < 40; ++k) {
        const double a = 0.157 * k;
        const pt::Vec3 c{120.0 * std::cos(a), 120.0 * std::sin(a), -300.0};
        scene.triangles.push_back(pt::make_triangle(c, c + pt::Vec3{12.0, 0.0, 0.0},
                                                    c + pt::Vec3{0.0, 12.0, 5.0}, {0.2, 0.8, 0.3},
                                                    pt::Material::diffuse));
    }
    scene.triangles.push_back(scene.triangles[7]);
    scene.build_bvh();
    ASSERT_FALSE(scene.bvh.empty());
    scene.camera = {{0.0, 0.0, 0.0}, {0.0, 0.0, -1.0}};
    scene.camera.origin = {0.0, 0.0, 120.0};  // camera rays start 140 ahead: at z = -20
    expect_same_as_scalar(scene, {16, 12, 16});
    expect_same_as_scalar(scene, {16, 12, 16}, pt::Integrator::nee);
}

TEST(PacketIntegratorTest, counts_every_sample_once) {
    const Rendered r = render_span(pt::cornell_box(), {20, 10, 8}, pt::Kernel::packet, 3, 5, 11);
    EXPECT_EQ(r.counts.samples, 11u * 8u);
    EXPECT_GE(r.counts.rays, r.counts.samples);  // at least the camera ray of each
}

TEST(LaneSamplerTest, vector_philox_is_random123s_philox) {
    std::mt19937_64 random(12345);
    for (int trial = 0; trial < 200; ++trial) {
        std::array<pt::LaneU64, 4> counter;
        std::array<pt::LaneU64, 2> key;
        std::vector<r123::Philox4x32::ctr_type> c(pt::kLaneCount);
        std::vector<r123::Philox4x32::key_type> k(pt::kLaneCount);
        for (std::size_t l = 0; l < pt::kLaneCount; ++l) {
            for (std::size_t w = 0; w < 4; ++w) {
                c[l].v[w] = static_cast<std::uint32_t>(random());
                counter[w][l] = c[l].v[w];
            }
            for (std::size_t w = 0; w < 2; ++w) {
                k[l].v[w] = static_cast<std::uint32_t>(random());
                key[w][l] = k[l].v[w];
            }
        }
        const std::array<pt::LaneU64, 4> lanes = pt::philox4x32_lanes(counter, key);
        for (std::size_t l = 0; l < pt::kLaneCount; ++l) {
            const r123::Philox4x32::ctr_type expected = r123::Philox4x32{}(c[l], k[l]);
            for (std::size_t w = 0; w < 4; ++w) {
                ASSERT_EQ(static_cast<std::uint32_t>(lanes[w][l]), expected.v[w]) << "trial " << trial;
                ASSERT_LT(static_cast<std::uint64_t>(lanes[w][l]), 1ull << 32);
            }
        }
    }
}

TEST(LaneSamplerTest, each_lane_draws_its_path_samplers_numbers_when_asked) {
    // Lanes draw at different moments (a mask per call); each must see its own stream in order.
    pt::LaneSampler lanes;
    std::vector<pt::PathSampler> scalar;
    for (std::size_t l = 0; l < pt::kLaneCount; ++l) {
        const pt::SampleKey key{static_cast<std::uint32_t>(l * 7), 3, static_cast<std::uint32_t>(l % 4), 11};
        scalar.emplace_back(key);
        scalar.back().next();
        scalar.back().next();
        lanes.start(l, key, 2);
    }
    std::mt19937 random(7);
    for (int call = 0; call < 100; ++call) {
        pt::LaneMask draw{false};
        for (std::size_t l = 0; l < pt::kLaneCount; ++l) {
            draw[l] = random() % 3 != 0;
        }
        const pt::Lanes u = lanes.next(draw);
        for (std::size_t l = 0; l < pt::kLaneCount; ++l) {
            if (draw[l]) {
                ASSERT_EQ(static_cast<double>(u[l]), scalar[l].next()) << "lane " << l << ", call " << call;
            }
        }
    }
}

TEST(LanesTest, exact_conversions_hold_at_their_limits) {
    for (const std::uint64_t v : {0ull, 1ull, 0xffffffffull, (1ull << 52) - 1}) {
        const pt::Lanes d = pt::to_lanes_exact(pt::LaneU64(v));
        EXPECT_EQ(static_cast<double>(d[0]), static_cast<double>(v));
        EXPECT_EQ(static_cast<std::uint64_t>(pt::to_u64_exact(d)[0]), v);
    }
    // floor at and just off the ties that round-to-nearest would get wrong.
    for (const double v :
         {0.0, 0.5, 1.0, 1.5, 2.5, 3.4999999999999996, 4.5, std::nextafter(1.0, 0.0), 123456.75}) {
        EXPECT_EQ(static_cast<double>(pt::floor_nonnegative(pt::Lanes(v))[0]), std::floor(v)) << v;
    }
    EXPECT_EQ(static_cast<std::uint64_t>(pt::mul_32x32(pt::LaneU64(0xffffffffu), 0xffffffffu)[0]),
              0xffffffffull * 0xffffffffull);
}

}  // namespace
