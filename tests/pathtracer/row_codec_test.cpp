// Rows as they travel to rank 0 (pathtracer/app/row_codec.hpp) and the image rank 0 makes of them
// (image_assembler.hpp): at each precision, the rows' sizes are the output's need; the checksum from
// the digests is that of the full-precision image; a PNG, PPM or PFM written from the rows has the
// very bytes of the one written from the full framebuffer; rows may arrive in any order; a row of the
// wrong size, a row outside the image, and a file the rows cannot make are refused.

#include "row_codec.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pt/checksum.hpp>
#include <pt/error.hpp>
#include <pt/image_io.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>

#include "image_assembler.hpp"
#include "test_dir.hpp"

namespace {

using pt::app::ImageAssembler;
using pt::app::RowPrecision;

constexpr RowPrecision kAll[] = {RowPrecision::linear64, RowPrecision::linear32, RowPrecision::display8,
                                 RowPrecision::digest};

// A small render, with values above 1 and exact zeros in it, as real images have.
const pt::Framebuffer& image() {
    static const pt::Framebuffer rendered = pt::render(pt::cornell_box(), pt::RenderSettings{23, 17, 4}, 1);
    return rendered;
}

std::string contents(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The image's rows encoded at `precision` and added in a shuffled order.
ImageAssembler assembled(RowPrecision precision, unsigned seed = 1) {
    ImageAssembler assembler(image().width(), image().height(), precision);
    std::vector<int> order(static_cast<std::size_t>(image().height()));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), std::mt19937(seed));
    for (const int y : order)
        assembler.add_row(y, pt::app::encode_row(image().row(y), precision));
    return assembler;
}

TEST(RowCodecTest, a_row_is_its_digest_and_the_pixels_at_the_outputs_precision) {
    EXPECT_EQ(pt::app::encoded_row_bytes(3840, RowPrecision::linear64), 8U + 3840U * 24U);
    EXPECT_EQ(pt::app::encoded_row_bytes(3840, RowPrecision::linear32), 8U + 3840U * 12U);
    EXPECT_EQ(pt::app::encoded_row_bytes(3840, RowPrecision::display8), 8U + 3840U * 3U);
    EXPECT_EQ(pt::app::encoded_row_bytes(3840, RowPrecision::digest), 8U);
    for (const RowPrecision precision : kAll) {
        const std::vector<std::uint8_t> row = pt::app::encode_row(image().row(5), precision);
        EXPECT_EQ(row.size(), pt::app::encoded_row_bytes(23, precision)) << pt::app::to_string(precision);
        EXPECT_EQ(pt::app::encoded_row_digest(row), pt::row_digest(image().row(5)));
    }
}

TEST(RowCodecTest, the_output_decides_the_precision) {
    EXPECT_EQ(pt::app::row_precision_for(std::nullopt), RowPrecision::digest);
    EXPECT_EQ(pt::app::row_precision_for("a.png"), RowPrecision::display8);
    EXPECT_EQ(pt::app::row_precision_for("a.PPM"), RowPrecision::display8);
    EXPECT_EQ(pt::app::row_precision_for("a.pfm"), RowPrecision::linear32);
    EXPECT_THROW(pt::app::row_precision_for("a.jpg"), pt::ImageError);
}

TEST(RowCodecTest, the_checksum_from_the_digests_is_the_full_images_at_every_precision_and_order) {
    for (const RowPrecision precision : kAll) {
        for (const unsigned seed : {1U, 2U, 3U})
            EXPECT_EQ(assembled(precision, seed).checksum(), pt::checksum(image()))
                << pt::app::to_string(precision);
    }
}

TEST(RowCodecTest, the_checksum_is_the_digests_of_the_rows_combined_in_row_order) {
    std::vector<std::uint64_t> digests;
    for (int y = 0; y < image().height(); ++y)
        digests.push_back(pt::row_digest(image().row(y)));
    EXPECT_EQ(pt::checksum(image()), pt::combine_row_digests(digests));
    std::swap(digests[0], digests[1]);
    EXPECT_NE(pt::checksum(image()), pt::combine_row_digests(digests)) << "the order of the rows must count";
}

TEST(RowCodecTest, linear64_rows_give_the_framebuffer_bit_for_bit) {
    const ImageAssembler assembler = assembled(RowPrecision::linear64);
    ASSERT_TRUE(assembler.linear().has_value());
    EXPECT_TRUE(*assembler.linear() == image());
}

TEST(RowCodecTest, files_written_from_the_rows_have_the_bytes_of_files_written_from_the_framebuffer) {
    const pt_test::TempDir dir;
    struct Case {
        const char* file;
        RowPrecision precision;
    };
    for (const Case& c : {Case{"i.png", RowPrecision::display8}, Case{"i.ppm", RowPrecision::display8},
                          Case{"i.pfm", RowPrecision::linear32}, Case{"i.png", RowPrecision::linear64},
                          Case{"i.pfm", RowPrecision::linear64}}) {
        const std::filesystem::path full = dir.path() / (std::string("full-") + c.file);
        const std::filesystem::path rows = dir.path() / (std::string("rows-") + c.file);
        pt::write_image(image(), full);
        assembled(c.precision).write(rows);
        EXPECT_EQ(contents(rows), contents(full))
            << c.file << " from " << pt::app::to_string(c.precision) << " rows";
    }
}

TEST(RowCodecTest, a_file_the_rows_cannot_make_is_refused_and_nothing_is_written) {
    const pt_test::TempDir dir;
    EXPECT_THROW(assembled(RowPrecision::display8).write(dir.path() / "x.pfm"), pt::ImageError);
    EXPECT_THROW(assembled(RowPrecision::linear32).write(dir.path() / "x.png"), pt::ImageError);
    EXPECT_THROW(assembled(RowPrecision::digest).write(dir.path() / "x.png"), pt::ImageError);
    EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(RowCodecTest, a_row_of_the_wrong_size_or_place_is_refused) {
    ImageAssembler assembler(image().width(), image().height(), RowPrecision::display8);
    std::vector<std::uint8_t> row = pt::app::encode_row(image().row(0), RowPrecision::display8);
    EXPECT_THROW(assembler.add_row(image().height(), row), std::invalid_argument);
    EXPECT_THROW(assembler.add_row(-1, row), std::invalid_argument);
    EXPECT_THROW(assembler.add_row(0, pt::app::encode_row(image().row(0), RowPrecision::linear32)),
                 std::invalid_argument);
    row.pop_back();
    EXPECT_THROW(assembler.add_row(0, row), std::invalid_argument);
    EXPECT_THROW(pt::app::encoded_row_digest(std::vector<std::uint8_t>(7)), std::invalid_argument);
}

}  // namespace
