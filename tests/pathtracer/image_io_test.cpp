#include <bit>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <png.h>
#include <pt/error.hpp>
#include <pt/image_io.hpp>
#include <pt/render.hpp>

#include "test_dir.hpp"

namespace {

/// A small image with values below 0, in (0, 1), at 1 and above 1, and no two pixels alike.
pt::Framebuffer test_pattern() {
    pt::Framebuffer image(5, 3);
    for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
            image.at(x, y) = {0.1 * x + 0.01 * y, 1.7 - 0.3 * x, -0.05 + 0.37 * y + 0.001 * x};
        }
    }
    return image;
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The RGB bytes of a binary PPM with maxval 255, checking its header.
std::vector<std::uint8_t> ppm_pixels(const std::filesystem::path& path, int width, int height) {
    const std::vector<std::uint8_t> bytes = read_file(path);
    const std::string header = "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
    EXPECT_GE(bytes.size(), header.size());
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(header.size())), header);
    return {bytes.begin() + static_cast<std::ptrdiff_t>(header.size()), bytes.end()};
}

/// The RGB bytes of a PNG decoded by libpng.
std::vector<std::uint8_t> png_pixels(const std::filesystem::path& path, int& width, int& height) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    EXPECT_NE(png_image_begin_read_from_file(&image, path.c_str()), 0) << image.message;
    image.format = PNG_FORMAT_RGB;
    std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(image));
    EXPECT_NE(png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr), 0) << image.message;
    width = static_cast<int>(image.width);
    height = static_cast<int>(image.height);
    return pixels;
}

TEST(ImageIoTest, display_conversion_is_smallpts) {
    EXPECT_EQ(pt::to_display_byte(-1.0), 0);
    EXPECT_EQ(pt::to_display_byte(0.0), 0);
    EXPECT_EQ(pt::to_display_byte(0.5), 186);  // int(0.5^(1/2.2) * 255 + 0.5)
    EXPECT_EQ(pt::to_display_byte(1.0), 255);
    EXPECT_EQ(pt::to_display_byte(7.0), 255);
}

TEST(ImageIoTest, format_follows_the_extension) {
    EXPECT_EQ(pt::image_format_for("a/b.png"), pt::ImageFormat::png);
    EXPECT_EQ(pt::image_format_for("x.PPM"), pt::ImageFormat::ppm);
    EXPECT_EQ(pt::image_format_for("x.pfm"), pt::ImageFormat::pfm);
    EXPECT_THROW(pt::image_format_for("x.jpg"), pt::ImageError);
    EXPECT_THROW(pt::image_format_for("png"), pt::ImageError);
}

TEST(ImageIoTest, pfm_round_trips_as_floats) {
    const pt_test::TempDir dir;
    const pt::Framebuffer image = test_pattern();
    const auto path = dir.path() / "image.pfm";
    pt::write_image(image, path);
    const pt::Framebuffer back = pt::read_pfm(path);
    ASSERT_EQ(back.width(), image.width());
    ASSERT_EQ(back.height(), image.height());
    for (int y = 0; y < image.height(); ++y) {
        for (int x = 0; x < image.width(); ++x) {
            EXPECT_EQ(back.at(x, y).x, static_cast<double>(static_cast<float>(image.at(x, y).x)));
            EXPECT_EQ(back.at(x, y).y, static_cast<double>(static_cast<float>(image.at(x, y).y)));
            EXPECT_EQ(back.at(x, y).z, static_cast<double>(static_cast<float>(image.at(x, y).z)));
        }
    }
}

// Every float of the file, in order: rows bottom to top, each pixel's r, g, b, little endian.
TEST(ImageIoTest, pfm_stores_rows_bottom_to_top_little_endian) {
    const pt_test::TempDir dir;
    pt::Framebuffer image(2, 2);
    image.at(0, 0) = {1.0, 2.0, 0.5};     // top left
    image.at(1, 0) = {-1.0, 0.25, 3.0};   // top right
    image.at(0, 1) = {4.0, 8.0, 16.0};    // bottom left
    image.at(1, 1) = {0.125, 0.0, 64.0};  // bottom right
    const auto path = dir.path() / "four.pfm";
    pt::write_image(image, path);
    const std::vector<std::uint8_t> bytes = read_file(path);
    const std::string header = "PF\n2 2\n-1.0\n";
    ASSERT_EQ(bytes.size(), header.size() + sizeof(float) * 3 * 4);
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(header.size())), header);
    const std::vector<float> expected = {4.0F, 8.0F, 16.0F, 0.125F, 0.0F,  64.0F,  // the bottom row first
                                         1.0F, 2.0F, 0.5F,  -1.0F,  0.25F, 3.0F};  // then the top row
    for (std::size_t i = 0; i < expected.size(); ++i) {
        const std::size_t at = header.size() + sizeof(float) * i;
        const std::uint32_t stored = std::uint32_t{bytes[at]} | std::uint32_t{bytes[at + 1]} << 8U |
                                     std::uint32_t{bytes[at + 2]} << 16U |
                                     std::uint32_t{bytes[at + 3]} << 24U;
        EXPECT_EQ(stored, std::bit_cast<std::uint32_t>(expected[i]))
            << "float " << i << " (" << expected[i] << ")";
    }
}

TEST(ImageIoTest, png_decodes_to_the_ppm_values) {
    const pt_test::TempDir dir;
    const pt::Framebuffer image = pt::render(pt::cornell_box(), {19, 13, 4}, 2);
    pt::write_image(image, dir.path() / "image.png");
    pt::write_image(image, dir.path() / "image.ppm");
    int width = 0;
    int height = 0;
    const std::vector<std::uint8_t> png = png_pixels(dir.path() / "image.png", width, height);
    EXPECT_EQ(width, 19);
    EXPECT_EQ(height, 13);
    const std::vector<std::uint8_t> ppm = ppm_pixels(dir.path() / "image.ppm", 19, 13);
    EXPECT_EQ(png, ppm);
    // Both are the framebuffer, top row first, through smallpt's display conversion.
    ASSERT_EQ(ppm.size(), 3 * image.size());
    for (std::size_t i = 0; i < image.size(); ++i) {
        EXPECT_EQ(ppm[3 * i], pt::to_display_byte(image.data()[i].x));
        EXPECT_EQ(ppm[3 * i + 1], pt::to_display_byte(image.data()[i].y));
        EXPECT_EQ(ppm[3 * i + 2], pt::to_display_byte(image.data()[i].z));
    }
}

TEST(ImageIoTest, writing_leaves_no_temporary_file_and_replaces_old_content) {
    const pt_test::TempDir dir;
    const auto path = dir.path() / "out.ppm";
    std::ofstream(path) << "old";
    pt::write_image(test_pattern(), path);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.ppm"});
    EXPECT_EQ(ppm_pixels(path, 5, 3).size(), 5u * 3u * 3u);
}

TEST(ImageIoTest, unknown_extension_creates_nothing) {
    const pt_test::TempDir dir;
    EXPECT_THROW(pt::write_image(test_pattern(), dir.path() / "out.bmp"), pt::ImageError);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(ImageIoTest, missing_directory_is_an_error) {
    const pt_test::TempDir dir;
    EXPECT_THROW(pt::write_image(test_pattern(), dir.path() / "missing" / "out.png"), pt::ImageError);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(ImageIoTest, failed_rename_removes_the_temporary_file) {
    // The destination is a non-empty directory, so everything works but the final rename.
    const pt_test::TempDir dir;
    const auto blocked = dir.path() / "blocked.png";
    std::filesystem::create_directory(blocked);
    std::ofstream(blocked / "keep") << "x";
    EXPECT_THROW(pt::write_image(test_pattern(), blocked), pt::ImageError);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"blocked.png"});
    EXPECT_TRUE(std::filesystem::exists(blocked / "keep"));
}

TEST(ImageIoTest, malformed_pfm_is_rejected) {
    const pt_test::TempDir dir;
    const auto path = dir.path() / "bad.pfm";
    std::ofstream(path, std::ios::binary) << "PF\n2 2\n-1.0\n" << std::string(10, '\0');  // too short
    EXPECT_THROW(pt::read_pfm(path), pt::ImageError);
    std::ofstream(path, std::ios::binary) << "P6\n2 2\n255\n";
    EXPECT_THROW(pt::read_pfm(path), pt::ImageError);
    EXPECT_THROW(pt::read_pfm(dir.path() / "absent.pfm"), pt::ImageError);
}

}  // namespace
