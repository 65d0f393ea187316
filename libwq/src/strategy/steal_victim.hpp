#pragma once
// Internal: how work_stealing decides whom to rob, and how long a thief that keeps coming back
// empty-handed waits before it asks again.
//
// Whom: the rank this thief last stole from, if that rank still had work after the steal (its reply
// says how many items it kept); otherwise a rank drawn uniformly at random from the others. Both rules
// are those of Taskflow's executor (T.-W. Huang, D.-L. Lin, C.-X. Lin and Y. Lin, "Taskflow: a
// lightweight parallel and heterogeneous task graph computing system", IEEE Transactions on Parallel
// and Distributed Systems 33(6), 2022; tf::Executor::_explore_task in taskflow/core/executor.hpp keeps
// the last successful victim `_vtm` and draws a random one after every failed steal).
//  - Random victims are what the bounds of randomized work stealing rest on (R. D. Blumofe and
//    C. E. Leiserson, "Scheduling multithreaded computations by work stealing", Journal of the ACM
//    46(5), 1999): every rank is asked equally often, so no rank becomes a hot spot.
//  - Returning to the last victim suits heterogeneous ranks: a steal leaves thief and victim with
//    about equal halves, so a victim that still has work when the thief has run dry again is slower
//    than the thief, which is the "slowest process" the report says to take work from.
//
// When: the first 2(Q+1) failed steals in a row go out at once, Q = P-1 being the number of victims
// (Taskflow's MAX_STEALS, after which its thread yields), but never more than kMaxFreeFailures = 64.
// Taskflow's Q is a machine's cores; at 4096 ranks 2(Q+1) would be 8192 requests per thief before
// the first pause, and in wq_simulate work_stealing's 4096 ranks over 86,400 items of 1 ms sent 18
// million messages, nearly all of them steals that found nothing, while rank 0 waited for its last
// results. With victims drawn at random, 64 failures in a row happen with probability (1-f)^64 when
// a fraction f of the others has work: under 2 % for f = 1/16, so by then work is scarce, the run
// is near its end, and a pause costs little. Up to 32 ranks the bound changes nothing.
// After that the thief pauses before each
// request, doubling the pause from kPauseMin up to kPauseMax (exponential back-off, as in
// T. E. Anderson, "The performance of spin lock alternatives for shared-memory multiprocessors", IEEE
// TPDS 1(1), 1990): work never appears out of nothing in a loop, it only moves, so when nobody has any
// the run is nearly over and flooding the others with requests would only slow down their last items.
// A success starts the count again.

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstddef>
#include <cstdint>

#include "../util/splitmix64.hpp"

namespace wq::detail {

/// Chooses the victims of one rank's steal requests and the pauses between unsuccessful ones.
/// Deterministic: the same (seed, rank) and the same replies give the same victims.
class VictimSelector {
public:
    /// The shortest pause, once a thief has failed 2(Q+1) times in a row.
    static constexpr std::chrono::microseconds kPauseMin{50};
    /// The longest pause; it bounds how late a thief learns of work that became stealable.
    static constexpr std::chrono::microseconds kPauseMax{1000};
    /// The most failed steals in a row that go out at once, before the pauses begin.
    static constexpr std::size_t kMaxFreeFailures = 64;

    /// The selector of rank `rank` of `ranks` >= 2, its random victims drawn from a generator keyed by
    /// (seed, rank), so that every rank draws a different sequence and runs are reproducible.
    VictimSelector(int rank, int ranks, std::uint64_t seed)
        : _rank(rank),
          _ranks(ranks),
          _state(splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(rank)))) {
        assert(ranks >= 2 && rank >= 0 && rank < ranks);
    }

    /// The rank to ask next: never this rank.
    [[nodiscard]] int next() {
        if (_last >= 0) {
            return _last;
        }
        // Uniform over the others: draw from Q = P-1 values and skip over this rank. The modulo's bias
        // is below Q / 2^64.
        const auto others = static_cast<std::uint64_t>(_ranks - 1);
        const auto draw = static_cast<int>(splitmix64(_state) % others);
        _state += kGolden;
        return draw < _rank ? draw : draw + 1;
    }

    /// Records the reply of `victim`: `stolen` items were handed over, `victim_kept` is what the victim
    /// still held after the split.
    void record(int victim, std::size_t stolen, std::size_t victim_kept) {
        if (stolen > 0) {
            _failures = 0;
            _last = victim_kept > 0 ? victim : -1;
        } else {
            ++_failures;
            _last = -1;
        }
    }

    /// How long to wait before the next request: zero for the first failures, then growing.
    [[nodiscard]] std::chrono::microseconds pause() const {
        const std::size_t free_failures =
            std::min(2 * static_cast<std::size_t>(_ranks), kMaxFreeFailures);  // 2(Q+1), Q = P-1
        if (_failures < free_failures) {
            return std::chrono::microseconds{0};
        }
        const std::size_t doublings = std::min<std::size_t>(_failures - free_failures, 16);
        return std::min(kPauseMax, kPauseMin * (std::int64_t{1} << doublings));
    }

    /// Unsuccessful steals since the last successful one.
    [[nodiscard]] std::size_t failures() const noexcept { return _failures; }

private:
    static constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;  // splitmix64's Weyl increment

    int _rank;
    int _ranks;
    std::uint64_t _state;
    int _last = -1;  // the victim to ask again, or -1 for a random one
    std::size_t _failures = 0;
};

}  // namespace wq::detail
