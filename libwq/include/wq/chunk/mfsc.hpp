#pragma once
/// @file
/// Modified fixed-size chunking (mFSC): fixed-size chunks whose size needs no estimate of the overhead
/// or the variance, chosen so that a run takes as many chunks as factoring would.
///
/// A. Mohammed, A. Eleliemy, F. M. Ciorba, F. Kasielke and I. Banicescu, "Experimental Verification and
/// Analysis of Dynamic Loop Scheduling in Scientific Applications", 17th International Symposium on
/// Parallel and Distributed Computing (ISPDC), 2018 (arXiv:1804.11115); implemented in their DLS4LB
/// library (https://github.com/unibas-dmi-hpc/DLS4LB), which this follows.
///
/// FSC's optimal chunk (wq/chunk/fixed.hpp) needs the per-chunk overhead h and the standard deviation
/// sigma of the item times, which are rarely known before the run. mFSC instead matches FAC2
/// (wq/chunk/fac2.hpp), which makes about P log2(N/P) chunks: with T = ceil(N/P) items per worker,
///     k = T ln 2 / ln T     (rounded to the nearest integer),
/// gives N / k = P ln T / ln 2 = P log2 T chunks. T = 1 gives k = 1 (ln 1 = 0).

#include <cstddef>
#include <string>

#include <wq/chunk/common.hpp>
#include <wq/chunk_policy.hpp>

namespace wq::chunk {

/// The mFSC chunk size for N = `total_items` items and P = `workers` >= 1 workers (asserted): the
/// formula of the file comment, at least 1 and at most T = ceil(N/P).
[[nodiscard]] std::size_t mfsc_chunk(std::size_t total_items, int workers) noexcept;

/// Policy "mfsc": mfsc_chunk(N, P) on every request (the last chunk takes what is left). Stateless.
class MfscPolicy final : public ChunkPolicy {
public:
    /// min(mfsc_chunk(N, P), remaining_items).
    [[nodiscard]] std::size_t next(const ChunkRequest& request) override;
    /// "mfsc".
    [[nodiscard]] std::string name() const override { return "mfsc"; }
};

}  // namespace wq::chunk
