#pragma once
/// A seeded pseudo-random permutation of 0..n-1 evaluated one position at a time, in O(1) memory:
/// a balanced Feistel network over the smallest even number of bits that covers n, with cycle walking
/// to stay inside 0..n-1 (Black & Rogaway, "Ciphers with Arbitrary Finite Domains", CT-RSA 2002).
/// Every rank computes the same permutation from the seed without storing or sending it, even for
/// index spaces far larger than memory.

#include <cstddef>
#include <cstdint>

#include "../util/splitmix64.hpp"

namespace wq::detail {

class RandomPermutation {
public:
    /// The permutation of 0..items-1 chosen by `seed`.
    RandomPermutation(std::size_t items, std::uint64_t seed) : _items(items), _seed(seed) {
        unsigned bits = 2;
        while (bits < 64 && (std::uint64_t{1} << bits) < items)
            bits += 2;
        _half_bits = bits / 2;
        _half_mask = (std::uint64_t{1} << _half_bits) - 1;
    }

    /// The item at `position` (< items); distinct positions give distinct items.
    [[nodiscard]] std::size_t operator()(std::size_t position) const {
        std::uint64_t x = position;
        do {
            x = encrypt(x);  // cycle walking: at most a few steps on average, since the domain < 4 n
        } while (x >= _items);
        return static_cast<std::size_t>(x);
    }

private:
    [[nodiscard]] std::uint64_t encrypt(std::uint64_t x) const {
        std::uint64_t left = x >> _half_bits;
        std::uint64_t right = x & _half_mask;
        for (std::uint64_t round = 0; round < rounds; ++round) {
            const std::uint64_t mixed = left ^ (mix(_seed ^ (round << 56U) ^ right) & _half_mask);
            left = right;
            right = mixed;
        }
        return (left << _half_bits) | right;
    }
    static std::uint64_t mix(std::uint64_t z) { return splitmix64(z); }  // the round function
    static constexpr std::uint64_t rounds =
        6;  // Luby-Rackoff needs 4 for security; 6 mixes small domains better
    std::uint64_t _items;
    std::uint64_t _seed;
    unsigned _half_bits = 1;
    std::uint64_t _half_mask = 1;
};

}  // namespace wq::detail
