#pragma once

#include <array>
#include <cstdint>

#include <pt/lanes.hpp>
#include <pt/sampler.hpp>

namespace pt {

/// Philox4x32-10 on every lane at once: lane l of the result is what Random123's r123::Philox4x32
/// gives for counter {c0[l], c1[l], c2[l], c3[l]} and key {k0[l], k1[l]} (each value below 2^32).
///
/// Random123 (sampler.hpp) has no SIMD form, so the rounds of Salmon et al., "Parallel Random
/// Numbers: As Easy as 1, 2, 3" (SC 2011), section 4.2, are written out here on 64-bit lanes, where
/// the 32x32-bit products fit whole; lane_sampler_test compares it with Random123 word for word.
inline std::array<LaneU64, 4> philox4x32_lanes(std::array<LaneU64, 4> counter, std::array<LaneU64, 2> key) {
    constexpr std::uint64_t kLow32 = 0xffffffffu;
    constexpr std::uint32_t kM0 = 0xD2511F53u;  // PHILOX_M4x32_0
    constexpr std::uint32_t kM1 = 0xCD9E8D57u;  // PHILOX_M4x32_1
    for (int round = 0; round < 10; ++round) {
        if (round > 0) {  // the Weyl key schedule between rounds
            key[0] = (key[0] + 0x9E3779B9u) & kLow32;
            key[1] = (key[1] + 0xBB67AE85u) & kLow32;
        }
        const LaneU64 product0 = mul_32x32(counter[0], kM0);
        const LaneU64 product1 = mul_32x32(counter[2], kM1);
        counter = {(product1 >> 32) ^ counter[1] ^ key[0], product1 & kLow32,
                   (product0 >> 32) ^ counter[3] ^ key[1], product0 & kLow32};
    }
    return counter;
}

/// (hi << 21 | lo >> 11) * 2^-53 per lane, as philox_uniform_pair() converts two words: the two parts
/// are converted separately (exactly) and their sum, below 2^53, is exact too.
inline Lanes to_unit_lanes(const LaneU64& hi, const LaneU64& lo) {
    return (to_lanes_exact(hi) * 0x1p21 + to_lanes_exact(lo >> 11)) * 0x1p-53;
}

/// philox_uniform_pair() per lane: the two numbers of Philox block `block` of each lane's stream.
inline std::array<Lanes, 2> philox_uniform_pair_lanes(const LaneU64& key_x, const LaneU64& key_y,
                                                      const LaneU64& subpixel, const LaneU64& sample,
                                                      const LaneU64& block, const LaneU64& frame = 0) {
    const std::array<LaneU64, 4> r = philox4x32_lanes({subpixel, sample, block, frame}, {key_x, key_y});
    return {to_unit_lanes(r[0], r[1]), to_unit_lanes(r[2], r[3])};
}

/// A PathSampler per lane: lane l hands out the numbers PathSampler gives its camera sample, in the
/// same order, drawing only in the lanes a call names.
///
/// Each Philox block holds two numbers: a lane whose even dimension is drawn computes the block for
/// all lanes at once (one vector Philox) and keeps the odd number for its next draw.
class LaneSampler {
public:
    /// Lane `lane` continues the stream of `key` at dimension `dimension`, which must be even (the
    /// packet integrator starts a lane after the two camera numbers, at dimension 2).
    void start(std::size_t lane, const SampleKey& key, std::uint32_t dimension) {
        _key_x[lane] = key.x;
        _key_y[lane] = key.y;
        _subpixel[lane] = key.subpixel;
        _sample[lane] = key.sample;
        _frame[lane] = key.frame;
        _next_block[lane] = static_cast<double>(dimension >> 1u);
        _odd_ready[lane] = false;
    }

    /// The next number of every lane in `draw`; other lanes get an unspecified value and keep theirs.
    Lanes next(const LaneMask& draw) {
        const LaneMask fresh = draw && !_odd_ready;
        Lanes result = _odd;
        if (stdx::any_of(fresh)) {
            const std::array<Lanes, 2> pair = philox_uniform_pair_lanes(_key_x, _key_y, _subpixel, _sample,
                                                                        to_u64_exact(_next_block), _frame);
            stdx::where(fresh, result) = pair[0];
            stdx::where(fresh, _odd) = pair[1];
            stdx::where(fresh, _next_block) = _next_block + 1.0;
        }
        // A lane that drew takes the cached odd number next time if it just computed a block.
        _odd_ready = (_odd_ready && !draw) || fresh;
        return result;
    }

private:
    LaneU64 _key_x = 0;
    LaneU64 _key_y = 0;
    LaneU64 _subpixel = 0;
    LaneU64 _sample = 0;
    LaneU64 _frame = 0;
    Lanes _next_block = 0.0;     // the Philox block a lane's next even dimension comes from
    Lanes _odd = 0.0;            // the odd number of the block last computed
    LaneMask _odd_ready{false};  // _odd holds the lane's next number
};

}  // namespace pt
