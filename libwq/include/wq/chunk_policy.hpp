#pragma once
/// @file
/// Chunk-size policies for master-worker self-scheduling: how many items the master hands a worker
/// that asks for work. Each published rule lives in its own pure function (wq/chunk/*.hpp), cited
/// there; a ChunkPolicy object carries the little state a rule needs between requests (the batch of
/// factoring, the measured rates of the adaptive rules) and calls the pure function.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace wq {

/// What the master knows when a worker asks for its next chunk.
struct ChunkRequest {
    std::size_t total_items = 0;      ///< N, the size of the index space.
    std::size_t remaining_items = 0;  ///< Items not yet handed out (> 0 whenever next() is called).
    int workers = 1;                  ///< P, the number of computing workers.
    int worker = 0;                   ///< The worker asking, in 0..P-1.
};

/// What a worker measured over one finished chunk; fed back to the adaptive policies.
struct ChunkReport {
    int worker = 0;              ///< The worker that computed the chunk.
    std::size_t items = 0;       ///< Items in the chunk (> 0).
    double busy_s = 0.0;         ///< Compute time spent on the chunk, in seconds.
    double sum_sq_item_s = 0.0;  ///< Sum of the squared per-item times (for the variance), s^2.
    /// The chunk's total time as the master saw it: from handing the chunk out to the arrival of its
    /// report, so the compute time plus the scheduling overhead (the grant's and the results' travel,
    /// the wait behind the worker's earlier chunk, the master's own delay in answering), in seconds. 0
    /// where it was not measured (a group's batch master); AWF-D and AWF-E then use busy_s.
    double elapsed_s = 0.0;
};

struct LoopHistory;

/// A chunk-size policy. next() must return a size in [1, remaining_items]. Not thread-safe: the master
/// calls it from one thread.
class ChunkPolicy {
public:
    virtual ~ChunkPolicy() = default;
    /// The size of the chunk to hand to `request.worker` now.
    [[nodiscard]] virtual std::size_t next(const ChunkRequest& request) = 0;
    /// Feedback on a finished chunk; the default ignores it (non-adaptive policies).
    virtual void record(const ChunkReport& /*report*/) {}
    /// Called by rank 0's master once, before the first next() of a run, when Options::loop is set:
    /// the policy may read what earlier calls of the same loop left there and update it (AWF's
    /// weights, wq/chunk/awf_time_step.hpp). The default ignores it. The policy may keep the reference
    /// for the run.
    virtual void attach(LoopHistory& /*loop*/) {}
    /// The canonical name of the policy with its parameters, e.g. "fixed:4" or "wf:1,2".
    [[nodiscard]] virtual std::string name() const = 0;
};

/// Makes a policy from its specification: "ss", "fixed:K" (also "fsc:K"), "mfsc", "gss", "tss", "fac2",
/// "wf:W0,W1,..." (one positive weight per worker), "awf" (weights carried across the calls of a loop,
/// Options::loop), "awf-b", "awf-c", "awf-d", "awf-e", "af". Throws wq::ConfigError
/// with one clear sentence for an unknown name or a malformed parameter; `workers` is P (the number of
/// weights of "wf" must equal it).
[[nodiscard]] std::unique_ptr<ChunkPolicy> make_chunk_policy(std::string_view spec, int workers);

/// The policy used when none is given: adaptive weighted factoring, chunk variant, AWF-C
/// (wq/chunk/awf.hpp). Why:
///   - few messages, like factoring (FAC2), which it starts as: about P log2(N/P) chunks, O(P log N),
///     where "ss" needs N;
///   - robust to variance nobody measured: each batch hands out only half of what remains, so a run of
///     slow items early on still leaves enough work to even out the end (Hummel, Schonberg and Flynn
///     found the fixed fraction 1/2 close to the variance-tuned factoring over a wide range of loads);
///   - robust to unequal workers, which FAC2 is not: it weighs each worker's chunks by its measured
///     rate, updated after every chunk, so a slow worker gets smaller chunks from its second on;
///   - no tuning: "fixed:K" needs K, "wf" needs weights known in advance.
/// Measured side by side (docs/BENCHMARKS.md, bench/scripts/default_policy.py; 256x192 at 64 spp, 2
/// ranks): with rank 1 three times slower, AWF-C finished at 1.06-1.09x the ideal where FAC2 took
/// 1.22-1.26x (and AF 1.07-1.10x, ss 1.05-1.12x); with equal ranks all four were within the
/// machine's noise of each other.
inline constexpr std::string_view default_chunk_policy = "awf-c";

/// The names make_chunk_policy() accepts, for --help texts and error messages.
[[nodiscard]] std::vector<std::string> chunk_policy_names();

/// Makes a fresh policy for a run with `workers` workers.
using ChunkPolicyFactory = std::function<std::unique_ptr<ChunkPolicy>(int workers)>;

/// The chunk policy of a run (Options::chunk): a specification for make_chunk_policy() ("gss",
/// "fixed:8", converted implicitly from a string), or a policy of your own. Only rank 0's master
/// makes the policy, once per run; every rank compares the name before the run starts.
class ChunkPolicySpec {
public:
    /// The default policy, default_chunk_policy.
    ChunkPolicySpec() : ChunkPolicySpec(std::string(default_chunk_policy)) {}
    /// A specification for make_chunk_policy(); a malformed one is reported when the run starts, as
    /// wq::ConfigError on every rank.
    ChunkPolicySpec(std::string spec);  // NOLINT(google-explicit-constructor): specs come from command lines
    /// As ChunkPolicySpec(std::string).
    ChunkPolicySpec(const char* spec)
        : ChunkPolicySpec(std::string(spec)) {}  // NOLINT(google-explicit-constructor)
    /// A policy of your own: `make(workers)` is called on rank 0 when a run starts. `name` stands for
    /// it when the ranks compare their configurations, so give it the same on every rank (and include
    /// the policy's parameters).
    ChunkPolicySpec(std::string name, ChunkPolicyFactory make);

    /// The specification, or the name of a policy of your own.
    [[nodiscard]] const std::string& name() const noexcept { return _name; }
    /// Makes the policy for `workers` workers. Throws wq::ConfigError for a bad specification.
    [[nodiscard]] std::unique_ptr<ChunkPolicy> make(int workers) const;

    friend bool operator==(const ChunkPolicySpec& a, const ChunkPolicySpec& b) { return a._name == b._name; }

private:
    std::string _name;
    ChunkPolicyFactory _make;  // empty: parse _name with make_chunk_policy()
};

}  // namespace wq
