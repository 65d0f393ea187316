#pragma once
/// @file
/// Adaptive weighted factoring, AWF-B, AWF-C, AWF-D and AWF-E: weighted factoring whose weights are
/// measured during the run instead of given.
///
/// R. L. Cariño and I. Banicescu, "Dynamic load balancing with adaptive factoring methods in scientific
/// applications", The Journal of Supercomputing 44(1), 2008, pp. 41-63. (AWF itself: I. Banicescu,
/// V. Velusamy and J. Devaprasad, "On the scalability of dynamic scheduling scientific applications with
/// adaptive weighted factoring", Cluster Computing 6(3), 2003, pp. 215-226.)
///
/// The rule, as in the paper:
///   - Worker i's performance is the weighted average time per item over the chunks it has finished,
///     chunk j (its j-th, from 1) weighing j so that recent chunks count more:
///         pi_i = sum_j j * t_ij / sum_j j * n_ij        (t_ij seconds, n_ij items).
///   - Its weight is its share of the total speed, normalised to sum to P:
///         w_i = P * (1/pi_i) / sum_k (1/pi_k).
///   - Chunk = ceil(w_i * R / (2P)), as in weighted factoring (wq/chunk/wf.hpp).
/// AWF-B recomputes the weights when a batch starts and takes R = R_b, the items remaining at the start
/// of the batch (batches as in FAC2); AWF-C recomputes them at every request and takes R = the items
/// remaining now.
///
/// Where the paper is silent we choose: a worker that has not reported yet, or whose reports all took
/// zero time (so its speed is unknown, not infinite), is given the mean rate of the workers that have
/// been measured, which makes its weight exactly 1; with no worker measured all weights are 1 and the
/// rule is FAC2.
///
/// AWF-D and AWF-E are AWF-B and AWF-C with t_ij the chunk's total time instead of its compute time:
/// the paper's "chunk times", which add the scheduling overhead, so that a worker whose requests and
/// results travel slowly (a remote node, a congested master) gets smaller chunks even where it computes
/// as fast as the others. libwq's master measures it (ChunkReport::elapsed_s) from handing the chunk out
/// to the arrival of its report; where that was not measured, the compute time stands in. (DLS4LB times
/// it on the worker, from receiving the chunk to finishing it; libwq's worker holds its next chunk
/// while it computes, so the master's view is the one that contains the overhead.) The original AWF,
/// whose weights change only between the time steps of an outer loop, is wq/chunk/awf_time_step.hpp.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <wq/chunk/common.hpp>
#include <wq/chunk/fac2.hpp>
#include <wq/chunk_policy.hpp>

namespace wq::chunk {

/// What AWF keeps of one worker: its chunk count and the chunk-index-weighted sums of times and sizes.
struct AwfRecord {
    std::size_t chunks = 0;        ///< Chunks reported so far; the next report is chunk j = chunks + 1.
    double weighted_time_s = 0.0;  ///< sum_j j * t_ij, seconds.
    double weighted_items = 0.0;   ///< sum_j j * n_ij.
};

/// `record` with one more finished chunk of `items` (> 0) items that took `busy_s` (>= 0, finite)
/// seconds, weighing it by its index j = record.chunks + 1. Asserts the preconditions.
[[nodiscard]] AwfRecord awf_add(AwfRecord record, std::size_t items, double busy_s) noexcept;

/// The measured rate 1/pi_i in items per second, or 0 when it is unknown (no report yet, or no
/// measurable time).
[[nodiscard]] double awf_rate(const AwfRecord& record) noexcept;

/// The weights w_i = P * rate_i / sum_k rate_k for the P = rates.size() workers, where a rate that is
/// not positive and finite means "unknown" and counts as the mean of the known rates. Sums to P; all 1
/// if no rate is known.
[[nodiscard]] std::vector<double> awf_weights(std::span<const double> rates);

/// Which of the paper's variants an AwfPolicy is.
enum class AwfVariant {
    batch,          ///< AWF-B: weights and R updated when a batch starts; compute times.
    chunk,          ///< AWF-C: weights and R updated at every request; compute times.
    batch_elapsed,  ///< AWF-D: as AWF-B, with the chunks' total times (ChunkReport::elapsed_s).
    chunk_elapsed,  ///< AWF-E: as AWF-C, with the chunks' total times.
};

/// The time AWF counts for a chunk of `variant`: busy_s for AWF-B/C; for AWF-D/E elapsed_s, or busy_s
/// where elapsed_s was not measured (0) or is shorter (clocks of two processes).
[[nodiscard]] double awf_chunk_time_s(AwfVariant variant, const ChunkReport& report) noexcept;

/// Policies "awf-b", "awf-c", "awf-d" and "awf-e". The first request of a run (remaining_items ==
/// total_items) starts afresh: equal weights, no measurements.
class AwfPolicy final : public ChunkPolicy {
public:
    /// @param variant which of the four; @param workers P >= 1 (asserted); requests must carry the same P.
    AwfPolicy(AwfVariant variant, int workers);
    /// ceil(w_i * R / (2P)) (see the file comment), in [1, remaining_items].
    [[nodiscard]] std::size_t next(const ChunkRequest& request) override;
    /// Adds the chunk to its worker's record; the weights change at the next update point.
    void record(const ChunkReport& report) override;
    /// "awf-b", "awf-c", "awf-d" or "awf-e".
    [[nodiscard]] std::string name() const override;
    /// The weights in use (sum P), as of the last update.
    [[nodiscard]] const std::vector<double>& weights() const noexcept { return _weights; }

private:
    void update_weights();

    AwfVariant _variant;
    std::vector<AwfRecord> _records;
    std::vector<double> _weights;
    FactoringBatches _batches;
};

}  // namespace wq::chunk
