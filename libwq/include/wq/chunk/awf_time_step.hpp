#pragma once
/// @file
/// Adaptive weighted factoring as first published (policy "awf"): weighted factoring whose weights are
/// measured in one time step of an application's outer loop and used in the next.
///
/// I. Banicescu, V. Velusamy and J. Devaprasad, "On the scalability of dynamic scheduling scientific
/// applications with adaptive weighted factoring", Cluster Computing 6(3), 2003, pp. 215-226.
///
/// Scientific codes often run the same parallel loop once per time step. AWF schedules each step with
/// weighted factoring (wq/chunk/wf.hpp: FAC2's batches, worker i's chunk ceil(w_i * R_b / (2P))) and
/// keeps the weights fixed within the step; between steps it updates them from what each worker did in
/// all the steps so far, step s weighing s so that recent steps count more:
///     pi_i = sum_s s * T_is / sum_s s * N_is    (T_is its compute time in step s, N_is its items),
///     w_i  = P * (1/pi_i) / sum_k (1/pi_k).
/// The first step has all weights 1 (it is FAC2). AWF-B..E (wq/chunk/awf.hpp) adapt within a call
/// instead, which a single call needs; "awf" pays off in loops whose workers keep their speeds.
///
/// In libwq a time step is one call of wq::map (map_to, for_each) with Options::loop set to the same
/// LoopHistory (wq/loop_history.hpp), which holds an AwfTimeSteps. Without it every call is a first step. As for
/// AWF-B/C, a worker that did nothing in any step so far counts at the mean rate of the others (weight 1).

#include <cstddef>
#include <string>
#include <vector>

#include <wq/chunk/awf.hpp>
#include <wq/chunk/fac2.hpp>
#include <wq/chunk_policy.hpp>

namespace wq::chunk {

/// What AWF carries from one time step to the next.
struct AwfTimeSteps {
    std::size_t steps = 0;            ///< Time steps folded into `records` so far.
    std::vector<AwfRecord> records;   ///< By worker: the step-index-weighted sums of finished steps.
    std::vector<double> step_time_s;  ///< By worker: its compute time in the current step so far.
    std::vector<double> step_items;   ///< By worker: its items in the current step so far.
};

/// Ends the current step: adds each worker's sums of the step to its record with weight s = steps + 1,
/// counts the step and clears the step's sums. A step in which no worker reported is not counted.
void awf_end_step(AwfTimeSteps& history);

/// The weights (sum P) for the next step from `history`'s records, P = records.size() (awf_weights()).
[[nodiscard]] std::vector<double> awf_step_weights(const AwfTimeSteps& history);

/// Policy "awf". Its state between steps lives in the loop's LoopHistory (attach()); without one it
/// keeps it for itself, and every run is a first step with weights 1.
class AwfTimeStepPolicy final : public ChunkPolicy {
public:
    /// @param workers P >= 1 (asserted); requests must carry the same P.
    explicit AwfTimeStepPolicy(int workers);
    /// ceil(w_i * R_b / (2P)) with this step's weights and FAC2's batches, in [1, remaining_items].
    [[nodiscard]] std::size_t next(const ChunkRequest& request) override;
    /// Adds the chunk's items and compute time to its worker's sums of the current step.
    void record(const ChunkReport& report) override;
    /// Takes the loop's history: ends the step the last call measured and sets this step's weights. A
    /// history made for another worker count starts afresh.
    void attach(LoopHistory& loop) override;
    /// "awf".
    [[nodiscard]] std::string name() const override { return "awf"; }
    /// The weights of this step (sum P).
    [[nodiscard]] const std::vector<double>& weights() const noexcept { return _weights; }

private:
    AwfTimeSteps _own;               // used until attach()
    AwfTimeSteps* _history = &_own;  // the loop's, once attached
    std::vector<double> _weights;
    FactoringBatches _batches;
};

}  // namespace wq::chunk
