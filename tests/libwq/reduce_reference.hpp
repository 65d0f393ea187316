#pragma once
// The serial reference both wq::reduce tests (reduce_test, mpi_reduce_test) compare against.

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace wq::test {

inline constexpr std::size_t kMillion = 1'000'000;

/// Terms from 3 down to 3e-6, of both signs: the order of summation changes the last bits.
inline double term(std::size_t item) {
    return 1.0 / static_cast<double>(item + 1) * (static_cast<double>(item % 7) - 3.0);
}

/// What wq::reduce promises, serially: blocks folded from 0.0 in item order, then the blocks in order.
inline double blocked_sum(std::size_t items, std::size_t block_items) {
    double sum = 0.0;
    for (std::size_t first = 0; first < items; first += block_items) {
        double block = 0.0;
        for (std::size_t item = first; item < std::min(items, first + block_items); ++item) {
            block += term(item);
        }
        sum += block;
    }
    return sum;
}

/// The plain left-to-right sum, which the grouping must differ from (the tests' teeth).
inline double naive_sum(std::size_t items) {
    double sum = 0.0;
    for (std::size_t item = 0; item < items; ++item) {
        sum += term(item);
    }
    return sum;
}

/// The bits of `value`, for exact comparison.
inline std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

}  // namespace wq::test
