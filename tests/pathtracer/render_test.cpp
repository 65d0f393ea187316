#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pt/checksum.hpp>
#include <pt/error.hpp>
#include <pt/render.hpp>

namespace {

// Small, odd, non-square: rows of different cost, a width that is no power of two.
constexpr pt::RenderSettings kSmall{37, 23, 8};

const pt::Scene& scene() {
    static const pt::Scene kCornell = pt::cornell_box();
    return kCornell;
}

/// The reference image, rendered once on one thread in top-to-bottom order.
const pt::Framebuffer& reference() {
    static const pt::Framebuffer kImage = pt::render(scene(), kSmall, 1);
    return kImage;
}

void expect_bit_identical(const pt::Framebuffer& a, const pt::Framebuffer& b) {
    ASSERT_EQ(a.width(), b.width());
    ASSERT_EQ(a.height(), b.height());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(pt::Vec3)), 0);
    EXPECT_EQ(pt::checksum(a), pt::checksum(b));
    EXPECT_TRUE(a == b);
}

double luminance(const pt::Vec3& c) { return (c.x + c.y + c.z) / 3.0; }

class ThreadCountTest : public ::testing::TestWithParam<int> {};

TEST_P(ThreadCountTest, framebuffer_is_bit_identical) {
    expect_bit_identical(pt::render(scene(), kSmall, GetParam()), reference());
}

INSTANTIATE_TEST_SUITE_P(RenderTest, ThreadCountTest, ::testing::Values(1, 2, 3));

TEST(RenderTest, rows_in_reverse_order_give_the_same_bits) {
    std::vector<int> rows(kSmall.height);
    std::iota(rows.rbegin(), rows.rend(), 0);
    for (const int threads : {1, 2}) {
        pt::Framebuffer image(kSmall.width, kSmall.height);
        pt::render_rows(scene(), kSmall, rows, image, threads);
        expect_bit_identical(image, reference());
    }
}

TEST(RenderTest, rows_in_shuffled_order_give_the_same_bits) {
    std::vector<int> rows(kSmall.height);
    std::iota(rows.begin(), rows.end(), 0);
    std::mt19937 generator(20240601);  // fixed: a reproducible shuffle
    std::shuffle(rows.begin(), rows.end(), generator);
    pt::Framebuffer image(kSmall.width, kSmall.height);
    pt::render_rows(scene(), kSmall, rows, image, 3);
    expect_bit_identical(image, reference());
}

TEST(RenderTest, checksum_is_pinned_across_builds_and_machines) {
    // The determinism contract promises the same bits everywhere (IEEE-754 only, no libm trig, no
    // FMA contraction). A change here means the algorithm, the sampler or the arithmetic changed:
    // update the value only when that was the intent, and say so in the commit.
    EXPECT_EQ(pt::to_hex(pt::checksum(reference())), "d92ca70f918f4195");
}

TEST(RenderTest, explicit_light_sampling_checksum_is_pinned_too) {
    // The same promise for --integrator nee, whose random numbers per diffuse vertex (two per light,
    // then two for the bounce) are part of the contract: both kernels, pinned.
    for (const pt::Kernel kernel : {pt::Kernel::packet, pt::Kernel::scalar}) {
        pt::RenderSettings settings = kSmall;
        settings.integrator = pt::Integrator::nee;
        settings.kernel = kernel;
        EXPECT_EQ(pt::to_hex(pt::checksum(pt::render(scene(), settings, 2))), "1880deb94d3dbbbf");
    }
}

TEST(RenderTest, single_row_rerendered_alone_matches_the_full_render) {
    for (const int row : {0, 11, kSmall.height - 1}) {
        std::vector<pt::Vec3> out(kSmall.width);
        pt::render_row(scene(), kSmall, row, out);
        const auto expected = reference().row(row);
        EXPECT_EQ(std::memcmp(out.data(), expected.data(), expected.size_bytes()), 0) << row;
    }
}

TEST(RenderTest, rows_not_listed_are_left_untouched) {
    pt::Framebuffer image(kSmall.width, kSmall.height);
    const std::vector<int> rows = {3};
    pt::render_rows(scene(), kSmall, rows, image, 2);
    for (int y = 0; y < kSmall.height; ++y) {
        const bool rendered = y == 3;
        const bool black = std::all_of(image.row(y).begin(), image.row(y).end(),
                                       [](const pt::Vec3& p) { return p == pt::Vec3{}; });
        EXPECT_NE(rendered, black) << y;
    }
}

TEST(RenderTest, spp_is_rounded_down_to_a_multiple_of_four) {
    const pt::RenderSettings eleven{kSmall.width, kSmall.height, 11};
    EXPECT_EQ(pt::effective_spp(eleven), 8);
    expect_bit_identical(pt::render(scene(), eleven, 2), reference());
}

TEST(RenderTest, image_looks_like_the_cornell_box_the_right_way_up) {
    const pt::RenderSettings settings{64, 48, 16};
    const pt::Framebuffer image = pt::render(scene(), settings, 2);
    double total = 0.0;
    pt::Vec3 left;
    pt::Vec3 right;
    for (int y = 0; y < settings.height; ++y) {
        for (int x = 0; x < settings.width; ++x) {
            const pt::Vec3& p = image.at(x, y);
            total += luminance(p);
            if (x < 6 && y > 12 && y < 36) {
                left += p;
            }
            if (x >= settings.width - 6 && y > 12 && y < 36) {
                right += p;
            }
        }
    }
    // Not black (smallpt's average is about 0.21) and not saturated.
    const double average = total / static_cast<double>(image.size());
    EXPECT_GT(average, 0.1);
    EXPECT_LT(average, 0.5);
    // Red wall on the left, blue wall on the right.
    EXPECT_GT(left.x, 1.5 * left.z);
    EXPECT_GT(right.z, 1.5 * right.x);
    // The light is in the top quarter of the image (row 0 is the top): the brightest row of the
    // centre columns is there, and the light's pixels are saturated white.
    int brightest = -1;
    double best = -1.0;
    for (int y = 0; y < settings.height; ++y) {
        double row_sum = 0.0;
        for (int x = 28; x < 36; ++x) {
            row_sum += luminance(image.at(x, y));
        }
        if (row_sum > best) {
            best = row_sum;
            brightest = y;
        }
    }
    EXPECT_LT(brightest, settings.height / 4);
    EXPECT_GT(best / 8.0, 0.95);
}

TEST(RenderTest, invalid_settings_are_rejected) {
    EXPECT_THROW(pt::render(scene(), {0, 10, 4}, 1), pt::SettingsError);
    EXPECT_THROW(pt::render(scene(), {10, -1, 4}, 1), pt::SettingsError);
    EXPECT_THROW(pt::render(scene(), {10, 10, 3}, 1), pt::SettingsError);
    EXPECT_THROW(pt::render(scene(), {10, 10, 4}, 0), pt::SettingsError);
    EXPECT_THROW(pt::render(scene(), {pt::kMaxImageSide + 1, 10, 4}, 1), pt::SettingsError);
    std::vector<pt::Vec3> short_row(9);
    EXPECT_THROW(pt::render_row(scene(), {10, 10, 4}, 0, short_row), pt::SettingsError);
    std::vector<pt::Vec3> row(10);
    EXPECT_THROW(pt::render_row(scene(), {10, 10, 4}, 10, row), pt::SettingsError);
    EXPECT_THROW(pt::render_row(scene(), {10, 10, 4}, -1, row), pt::SettingsError);
    pt::Framebuffer wrong_size(10, 11);
    const std::vector<int> rows = {0};
    EXPECT_THROW(pt::render_rows(scene(), {10, 10, 4}, rows, wrong_size, 1), pt::SettingsError);
    pt::Framebuffer image(10, 10);
    const std::vector<int> bad_rows = {0, 10};
    EXPECT_THROW(pt::render_rows(scene(), {10, 10, 4}, bad_rows, image, 1), pt::SettingsError);
    const std::vector<int> repeated_rows = {2, 5, 2};
    EXPECT_THROW(pt::render_rows(scene(), {10, 10, 4}, repeated_rows, image, 2), pt::SettingsError);
    EXPECT_TRUE(image == pt::Framebuffer(10, 10));  // nothing rendered before the error
}

}  // namespace
