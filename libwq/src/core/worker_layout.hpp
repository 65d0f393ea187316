#pragma once
// Internal: which ranks compute. Strategies count in workers, not ranks: worker w is rank
// w + offset, where the offset is 1 when rank 0 only coordinates (CoordinatorMode::dedicated) and
// 0 otherwise.

namespace wq::detail {

/// Which ranks compute: every rank, or all but rank 0 (whose coordinator then has the rank alone).
struct WorkerLayout {
    int offset = 0;  ///< Worker w is rank w + offset.
    int ranks = 1;   ///< Ranks of the transport.

    [[nodiscard]] int workers() const noexcept { return ranks - offset; }
    [[nodiscard]] int rank_of(int worker) const noexcept { return worker + offset; }
    [[nodiscard]] int worker_of(int rank) const noexcept { return rank - offset; }
};

}  // namespace wq::detail
