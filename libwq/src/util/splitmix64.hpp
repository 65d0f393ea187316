#pragma once
// splitmix64 (G. L. Steele, D. Lea and C. H. Flood, "Fast splittable pseudorandom number generators",
// OOPSLA 2014): the one 64-bit mixer of libwq. Its finaliser, applied to a Weyl sequence, is the
// generator; applied to a key, it is a hash whose every output bit depends on every input bit. Used
// for the random strategy's permutation, work_stealing's victim choice and the injected delays.

#include <cstdint>

namespace wq::detail {

/// splitmix64's output for state `x`: the state advanced by the golden-ratio increment, then mixed.
[[nodiscard]] constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31U);
}

}  // namespace wq::detail
