// Animation in the renderer's core: a sphere's sine motion (pt/motion.hpp), the frame index in the
// random numbers' key (sampler.hpp), and scene files with "motion".

#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>
#include <pt/checksum.hpp>
#include <pt/error.hpp>
#include <pt/motion.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>
#include <pt/scene_file.hpp>

#ifndef PT_SCENES_DIR
#error "PT_SCENES_DIR must name pathtracer/scenes"
#endif

namespace {

constexpr pt::RenderSettings kSmall{19, 13, 4};

/// The Cornell box with its mirror ball (sphere 6) swinging along x.
pt::Scene moving_box(double amplitude = 9.0, double period = 8.0, double phase = 0.0) {
    pt::Scene scene = pt::cornell_box();
    scene.motions.push_back({6, {{1.0, 0.0, 0.0}, amplitude, period, phase}});
    return scene;
}

pt::Framebuffer render_frame(const pt::Scene& scene, int frame, pt::Kernel kernel = pt::Kernel::packet) {
    pt::RenderSettings settings = kSmall;
    settings.frame = frame;
    settings.kernel = kernel;
    return pt::render(pt::scene_at_frame(scene, frame), settings, 1);
}

TEST(MotionTest, a_sine_is_exactly_zero_at_frame_0_and_swings_by_its_amplitude) {
    const pt::SineMotion m{{0.0, 1.0, 0.0}, 5.0, 8.0, 0.0};
    const pt::Vec3 at_0 = pt::displacement(m, 0);
    EXPECT_EQ(at_0.x, 0.0);
    EXPECT_EQ(at_0.y, 0.0);
    EXPECT_EQ(at_0.z, 0.0);
    EXPECT_NEAR(pt::displacement(m, 2).y, 5.0, 1e-12);                               // a quarter period
    EXPECT_NEAR(pt::displacement(m, 4).y, 0.0, 1e-12);                               // half
    EXPECT_NEAR(pt::displacement(m, 6).y, -5.0, 1e-12);                              // three quarters
    EXPECT_NEAR(pt::displacement(m, 9).y, 5.0 * std::sin(2.0 * M_PI / 8.0), 1e-12);  // into the second swing
    EXPECT_EQ(pt::displacement(m, 3).x, 0.0);                                        // along its axis only
    const pt::SineMotion quarter{{0.0, 1.0, 0.0}, 5.0, 8.0, 0.25};
    EXPECT_NEAR(pt::displacement(quarter, 0).y, 5.0, 1e-12);  // the phase is in periods
}

TEST(MotionTest, a_posed_scene_is_still_and_moves_only_the_moving_sphere) {
    const pt::Scene scene = moving_box();
    const pt::Scene posed = pt::scene_at_frame(scene, 2);
    EXPECT_TRUE(posed.motions.empty());
    ASSERT_EQ(posed.spheres.size(), scene.spheres.size());
    for (std::size_t i = 0; i < scene.spheres.size(); ++i) {
        if (i == 6) {
            EXPECT_NEAR(posed.spheres[i].center.x, scene.spheres[i].center.x + 9.0, 1e-12);
        } else {
            EXPECT_TRUE(posed.spheres[i].center == scene.spheres[i].center) << i;
        }
    }
    EXPECT_EQ(pt::checksum(pt::scene_at_frame(scene, 0)), pt::checksum(pt::cornell_box()));
}

TEST(MotionTest, the_renderer_refuses_a_scene_that_was_not_posed) {
    EXPECT_THROW((void)pt::render(moving_box(), kSmall, 1), pt::SettingsError);
    std::vector<pt::Vec3> row(static_cast<std::size_t>(kSmall.width));
    EXPECT_THROW(pt::render_row(moving_box(), kSmall, 0, row), pt::SettingsError);
}

TEST(MotionTest, frame_0_is_the_still_image_bit_for_bit) {
    EXPECT_TRUE(render_frame(moving_box(), 0) == pt::render(pt::cornell_box(), kSmall, 1));
}

TEST(MotionTest, every_frame_has_noise_of_its_own_even_in_a_still_scene) {
    const pt::Framebuffer frame_0 = render_frame(pt::cornell_box(), 0);
    const pt::Framebuffer frame_1 = render_frame(pt::cornell_box(), 1);
    EXPECT_NE(pt::checksum(frame_0), pt::checksum(frame_1));
    // The same picture, though: the means over the image agree closely.
    double mean_0 = 0.0;
    double mean_1 = 0.0;
    for (std::size_t i = 0; i < frame_0.size(); ++i) {
        mean_0 += frame_0.data()[i].x;
        mean_1 += frame_1.data()[i].x;
    }
    EXPECT_NEAR(mean_0 / static_cast<double>(frame_0.size()), mean_1 / static_cast<double>(frame_1.size()),
                0.05);
}

TEST(MotionTest, the_moving_ball_changes_the_picture_beyond_the_noise) {
    // Frame 2 of the moving box against frame 2 of the still box (the same random numbers): only the
    // ball's move can make them differ.
    const pt::Framebuffer moving = render_frame(moving_box(), 2);
    const pt::Framebuffer still = render_frame(pt::cornell_box(), 2);
    int changed = 0;
    for (std::size_t i = 0; i < moving.size(); ++i) {
        changed += moving.data()[i] == still.data()[i] ? 0 : 1;
    }
    EXPECT_GT(changed, 10);
    EXPECT_LT(changed, static_cast<int>(moving.size()));  // the far walls' pixels that see no ball stay
}

TEST(MotionTest, both_kernels_and_both_integrators_give_the_same_bits_at_any_frame) {
    for (const int frame : {1, 7, 99999}) {
        for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
            pt::RenderSettings settings = kSmall;
            settings.frame = frame;
            settings.integrator = integrator;
            settings.kernel = pt::Kernel::packet;
            const pt::Scene posed = pt::scene_at_frame(moving_box(), frame);
            const pt::Framebuffer packet = pt::render(posed, settings, 1);
            settings.kernel = pt::Kernel::scalar;
            EXPECT_TRUE(packet == pt::render(posed, settings, 1)) << "frame " << frame;
        }
    }
}

// Motion and the other shapes together: the light of shapes.json (sphere 6, radius 600, poking
// through the ceiling) bobbing along y above the torus mesh (under its hierarchy) and the cylinders.
TEST(MotionTest, a_moving_light_over_meshes_and_cylinders_gives_the_same_bits_in_both_kernels) {
    pt::Scene scene = pt::load_scene(std::string(PT_SCENES_DIR) + "/shapes.json");
    ASSERT_FALSE(scene.bvh.empty());
    ASSERT_FALSE(scene.cylinders.empty());
    scene.motions.push_back({6, {{0.0, 1.0, 0.0}, 3.0, 8.0, 0.25}});
    std::vector<pt::Framebuffer> frames;
    for (const int frame : {0, 4}) {
        for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
            pt::RenderSettings settings = kSmall;
            settings.frame = frame;
            settings.integrator = integrator;
            settings.kernel = pt::Kernel::packet;
            const pt::Scene posed = pt::scene_at_frame(scene, frame);
            EXPECT_FALSE(posed.bvh.empty());
            const pt::Framebuffer packet = pt::render(posed, settings, 1);
            settings.kernel = pt::Kernel::scalar;
            EXPECT_TRUE(packet == pt::render(posed, settings, 1)) << "frame " << frame;
            frames.push_back(packet);
        }
    }
    // Phase 1/4: the light is 3 up at frame 0 and 3 down at frame 4 (period 8). The still scene at
    // frame 4 has the same random numbers, so only the light's move can tell the two apart.
    pt::Scene still = scene;
    still.motions.clear();
    pt::RenderSettings settings = kSmall;
    settings.frame = 4;
    EXPECT_FALSE(frames[2] == pt::render(still, settings, 1));
}

TEST(MotionTest, the_frame_is_the_last_word_of_the_philox_counter) {
    for (const std::uint32_t frame : {0u, 1u, 5u, 99999u}) {
        const pt::SampleKey key{3, 4, 1, 2, frame};
        const r123::Philox4x32::ctr_type r = r123::Philox4x32{}({{1u, 2u, 7u, frame}}, {{3u, 4u}});
        const double expected =
            static_cast<double>((static_cast<std::uint64_t>(r[0]) << 21) | (r[1] >> 11)) * 0x1p-53;
        EXPECT_EQ(pt::philox_uniform_pair(key, 7)[0], expected) << "frame " << frame;
    }
    EXPECT_NE(pt::philox_uniform_pair({3, 4, 1, 2, 1}, 0), pt::philox_uniform_pair({3, 4, 1, 2, 0}, 0));
}

TEST(MotionTest, frames_out_of_range_are_rejected) {
    pt::RenderSettings settings = kSmall;
    settings.frame = -1;
    EXPECT_THROW(pt::validate(settings), pt::SettingsError);
    settings.frame = pt::kMaxFrames;
    EXPECT_THROW(pt::validate(settings), pt::SettingsError);
}

TEST(MotionTest, the_shipped_moving_cornell_box_is_cornell_json_with_a_swinging_mirror) {
    const pt::Scene moving = pt::load_scene(std::filesystem::path(PT_SCENES_DIR) / "cornell_moving.json");
    ASSERT_EQ(moving.motions.size(), 1u);
    EXPECT_EQ(moving.motions[0].sphere, 6u);  // the mirror ball
    EXPECT_TRUE(moving.motions[0].sine.axis == (pt::Vec3{1.0, 0.0, 0.0}));
    EXPECT_EQ(moving.motions[0].sine.amplitude, 9.0);
    EXPECT_EQ(moving.motions[0].sine.period_frames, 50.0);
    const pt::Scene still = pt::load_scene(std::filesystem::path(PT_SCENES_DIR) / "cornell.json");
    EXPECT_EQ(pt::checksum(pt::scene_at_frame(moving, 0)), pt::checksum(still));
    EXPECT_NE(pt::checksum(moving), pt::checksum(still));  // ranks can tell them apart
}

TEST(MotionTest, an_axis_may_be_named_or_given_as_a_list_which_is_normalised) {
    const auto axis_of = [](const std::string& axis) {
        const std::string text = R"({"spheres": [{"radius": 1, "position": [0, 0, 0], "emission": [1, 1, 1],
            "motion": {"type": "sine", "axis": )" +
                                 axis + R"(, "amplitude": 2, "period": 10}}]})";
        const pt::Scene scene = pt::parse_scene(text, "t.json");
        EXPECT_EQ(scene.motions.size(), 1u);
        EXPECT_EQ(scene.motions[0].sine.phase_turns, 0.0);  // the default
        return scene.motions[0].sine.axis;
    };
    EXPECT_TRUE(axis_of(R"("y")") == (pt::Vec3{0.0, 1.0, 0.0}));
    EXPECT_TRUE(axis_of(R"("z")") == (pt::Vec3{0.0, 0.0, 1.0}));
    const pt::Vec3 listed = axis_of("[0, 3, 4]");
    EXPECT_NEAR(listed.y, 0.6, 1e-15);
    EXPECT_NEAR(listed.z, 0.8, 1e-15);
}

}  // namespace
