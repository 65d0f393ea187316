#include <cstring>

#include <gtest/gtest.h>

#define XXH_INLINE_ALL  // header-only, like the library
#include <pt/checksum.hpp>
#include <xxhash.h>

namespace {

TEST(ChecksumTest, is_xxh64_of_the_xxh64s_of_the_rows_raw_doubles) {
    pt::Framebuffer image(3, 2);
    image.at(2, 1) = {0.25, 0.5, 1.0};
    const std::uint64_t rows[2] = {XXH64(image.row(0).data(), sizeof(double) * 3 * 3, 0),
                                   XXH64(image.row(1).data(), sizeof(double) * 3 * 3, 0)};
    EXPECT_EQ(pt::checksum(image), XXH64(rows, sizeof rows, 0));
}

TEST(ChecksumTest, changes_with_a_single_bit) {
    pt::Framebuffer image(4, 4);
    image.at(1, 1) = {0.3, 0.3, 0.3};
    const std::uint64_t before = pt::checksum(image);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &image.at(1, 1).y, sizeof bits);
    bits ^= 1u;  // flip the least significant bit of one component
    std::memcpy(&image.at(1, 1).y, &bits, sizeof bits);
    EXPECT_NE(pt::checksum(image), before);
}

TEST(ChecksumTest, depends_on_pixel_position) {
    pt::Framebuffer a(2, 2);
    pt::Framebuffer b(2, 2);
    a.at(0, 0) = {1.0, 0.0, 0.0};
    b.at(1, 0) = {1.0, 0.0, 0.0};
    EXPECT_NE(pt::checksum(a), pt::checksum(b));
}

TEST(ChecksumTest, hex_is_sixteen_lowercase_digits) {
    EXPECT_EQ(pt::to_hex(0), "0000000000000000");
    EXPECT_EQ(pt::to_hex(0xDEADBEEF0123ABCDull), "deadbeef0123abcd");
}

}  // namespace
