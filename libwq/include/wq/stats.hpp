#pragma once
/// @file
/// What a run measured, per rank, gathered on rank 0.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <wq/options.hpp>
#include <wq/trace.hpp>

namespace wq {

/// One rank's share of a run.
struct RankStats {
    int rank = 0;                    ///< The rank.
    std::size_t items = 0;           ///< Items it computed.
    std::size_t chunks = 0;          ///< Chunks (contiguous ranges) it computed.
    double busy_s = 0.0;             ///< Time spent in the body (wrappers such as wq::testing's included).
    double idle_s = 0.0;             ///< The rest of the run's wall time on this rank's worker.
    std::uint64_t messages = 0;      ///< Messages this rank sent (coordinator's included on rank 0).
    std::uint64_t result_bytes = 0;  ///< Bytes of encoded results this rank sent.
    std::uint64_t largest_message_bytes = 0;  ///< The largest result message this rank sent.
    std::uint64_t peak_rss_bytes = 0;         ///< Peak resident set size of the process.
    double wall_s = 0.0;  ///< Wall time of the run on this rank, from start to the end of its work.
    /// CPU time of the whole process during the run (every thread: the worker, rank 0's coordinator,
    /// the body's own threads, MPI's), from getrusage: what the run cost, not just how long it took.
    double cpu_s = 0.0;
    /// Options::reissue: items this rank was handed again because another rank held them too long.
    std::size_t reissued_items = 0;
    /// Options::reissue, on rank 0: results of this rank's that arrived after another copy of the same
    /// items had been delivered, and were dropped (counted in items).
    std::size_t duplicate_items = 0;
};

/// What one item cost, recorded when Options::record_costs is set.
struct ItemCost {
    int rank = -1;         ///< The rank that computed the item.
    double seconds = 0.0;  ///< The body's time for the item alone (wrappers such as wq::testing's included).
};

/// An item whose body threw and was computed again (Options::retries).
struct RetriedItem {
    std::size_t item = 0;  ///< The item whose body threw.
    int rank = -1;         ///< The rank where it threw.
    std::string error;     ///< What it said.
};

/// One candidate of strategy "auto" (wq/auto_strategy.hpp) and what the simulation predicted for it.
struct CandidatePrediction {
    std::string strategy;  ///< The strategy's name.
    std::string chunk;     ///< Its chunk policy (master_worker), else empty.
    /// The simulated makespan in seconds; NaN if it was not simulated (`note` says why).
    double predicted_makespan_s = 0.0;
    std::string note;  ///< Why it was not simulated or failed; empty otherwise.
};

/// The outcome of a run. Complete on rank 0; other ranks hold only their own entry in `ranks` and
/// nothing in `events` and `costs`.
struct RunReport {
    /// On rank 0: every rank's statistics, indexed by rank. On other ranks: one entry, their own.
    std::vector<RankStats> ranks;
    double wall_s =
        0.0;  ///< Wall time of the run: rank 0's coordinator's on rank 0, the rank's own elsewhere.
    /// Where rank 0's coordinator ran (automatic resolved to what it chose); the same on every rank.
    CoordinatorMode coordinator = CoordinatorMode::automatic;
    /// On rank 0: the time the coordinator used. `dedicated`: the CPU time of rank 0's thread
    /// (getrusage RUSAGE_THREAD). `thread`: the coordinator thread's CPU time plus the wall time rank
    /// 0's worker spent coordinating for it between items. `inline`: that wall time alone. (Wall time,
    /// as a CPU clock per turn would cost a system call per item; on a loaded machine it overstates.)
    double coordinator_cpu_s = 0.0;
    /// On rank 0 with the coordinator on a thread of its own: that thread's CPU time alone (getrusage
    /// RUSAGE_THREAD), the exact cost of its waiting; 0 in the other modes.
    double coordinator_thread_cpu_s = 0.0;
    /// With Options::trace, on rank 0: every rank's events (wq/trace.hpp), ordered by start time.
    std::vector<TraceEvent> events;
    /// With Options::record_costs, on rank 0: one entry per item, indexed by item.
    std::vector<ItemCost> costs;
    /// With Options::retries, on rank 0: every failure that was retried, in the order they happened
    /// (an item that failed twice is here twice).
    std::vector<RetriedItem> retries;
    /// With Options::resume, on rank 0: the items whose results came from the journal, not from this run.
    std::size_t replayed_items = 0;
    /// With Options::resume, on rank 0: what was cut off a damaged journal, and why (empty if nothing).
    std::string journal_warning;
    /// On rank 0: ranks that had not said they were done when the run ended without them, silent for
    /// longer than Options::silent_rank_s after every result was in (their entries in `ranks` hold
    /// what rank 0 saw of them). Empty in a run every rank finished.
    std::vector<int> left_behind;

    /// With strategy "auto" (wq/auto_strategy.hpp), on every rank: the strategy the run used.
    std::string chosen_strategy;
    /// With strategy "auto", on every rank: the chunk policy the run used (master_worker), else empty.
    std::string chosen_chunk;
    /// With strategy "auto", on rank 0: every candidate and its predicted makespan, in the order
    /// simulated (empty when nothing was simulated).
    std::vector<CandidatePrediction> candidates;
    /// With strategy "auto", on rank 0: why this choice (or why the default), as printed on stderr.
    std::string auto_note;
};

}  // namespace wq
