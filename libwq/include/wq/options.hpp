#pragma once
/// @file
/// How a run is scheduled: the strategy, its chunk policy, where rank 0's coordinator runs, and their
/// knobs, chosen in code or by name at run time.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <wq/chunk_policy.hpp>
#include <wq/strategy.hpp>

namespace wq {

struct LoopHistory;

/// Where rank 0's coordinator (the collector of results, the master of master_worker) does its work.
enum class CoordinatorMode {
    /// `thread` if the transport allows two threads at once (MPI_THREAD_MULTIPLE), else `inline`.
    automatic,
    /// On a thread of its own beside rank 0's worker. Needs a transport that allows two threads at
    /// once; the thread sleeps while it waits, so rank 0 still computes at full speed.
    thread,
    /// On rank 0's calling thread, between its own items (the transport is only ever used from that
    /// thread, as MPI_THREAD_FUNNELED, SERIALIZED and SINGLE require). Messages wait while rank 0
    /// computes an item, so other ranks' requests are answered one item late at worst: keep items
    /// short or use prefetch.
    inline_,
    /// On rank 0's calling thread, which computes nothing: the strategy's workers are ranks 1..P-1.
    /// Needs at least two ranks; for many ranks or very fine chunks, where one core coordinating
    /// beats P answering late.
    dedicated,
};

/// The name of a mode on a command line: "auto", "thread", "inline", "dedicated".
[[nodiscard]] std::string_view coordinator_mode_name(CoordinatorMode mode) noexcept;
/// The mode called `name`; throws wq::ConfigError for any other name.
[[nodiscard]] CoordinatorMode parse_coordinator_mode(std::string_view name);

/// The options of one run. Every rank must pass the same values (except where noted); libwq checks
/// that they agree before any work starts and throws wq::ConfigError on every rank if they do not.
struct Options {
    /// The strategy (a StrategyKind or a name, or "auto": chosen by simulation, wq/auto_strategy.hpp).
    /// master_worker is the default because it balances any cost profile without knowing it in advance.
    Strategy strategy;
    /// The chunk policy of master_worker (a specification, see make_chunk_policy(), or a policy of your
    /// own); the other strategies ignore it.
    ChunkPolicySpec chunk;
    /// master_worker: how many requests a worker keeps in flight beyond the one its next chunk answers.
    /// The first 1 + prefetch requests go out alone; after that each chunk's last result message
    /// carries the next request. A worker holds at most one chunk sized by the policy: the master
    /// answers the others with single items, which keep the worker busy while its next chunk travels
    /// without committing work ahead of need. 1 hides the master's round trip. >= 0.
    int prefetch = 1;
    /// master_worker only: 0 or 1 (the default) for one master on rank 0; G >= 2 splits the workers
    /// into groups of G consecutive ones (the last group may be smaller; one group if G exceeds
    /// them), each served by a sub-master on its first worker, the group's leader, which computes
    /// too. Rank 0's master then hands each leader a batch (the chunk policy's next chunks for the
    /// group's members, summed, so batches shrink towards the end as the policy's chunks do), and
    /// the leader splits its batches into chunks for its members with the same policy, asking for
    /// the next batch when half of its last one is handed out. Rank 0 then answers one request per
    /// batch instead of one per chunk, and the leaders relay their members' results, hellos and
    /// dones to rank 0 in bundles (a result arrives up to one of its leader's items later). For many
    /// ranks with small chunks, where a single master saturates. The two-level master-worker model of A.
    /// Eleliemy and F. M. Ciorba, "Hierarchical Dynamic Loop Self-Scheduling on Distributed-Memory
    /// Systems Using an MPI+MPI Approach", 20th International Workshop on Parallel and Distributed
    /// Scientific and Engineering Computing (PDSEC), 2019 (arXiv:1903.09510). >= 0.
    int group_size = 0;
    /// static_block only: the most items its worker computes per call of the body (so that results
    /// stream to rank 0 while the block is computed, and an abort stops it within one call); >= 1.
    /// static_cyclic, random, work_stealing and adaptive compute one item per call.
    std::size_t grain = 1;
    /// The seed of the `random` strategy's permutation and of work_stealing's choice of victims.
    std::uint64_t seed = 0x5eedULL;
    /// The largest result message, in bytes: a chunk's results go to rank 0 in pieces of at most this
    /// size, so a worker never holds more than about two pieces, however large the chunk. A range body
    /// is called on sub-ranges sized to fit (learned from the bytes per item so far); an item body's
    /// results are sent whenever they reach the size. A single item larger than this travels alone.
    /// From 1 KiB to 1 GiB, far below the 2 GiB an MPI message can hold.
    std::size_t max_message_bytes = std::size_t{1} << 20U;
    /// Where rank 0's coordinator runs. The default picks what the transport allows.
    CoordinatorMode coordinator = CoordinatorMode::automatic;
    /// The application's own configuration (for example "1024x768 spp=64"), compared across ranks
    /// with the rest, so that ranks started with different inputs are detected.
    std::string fingerprint;

    /// Observability: record every chunk, and the strategy's requests, steals and reassignments, as
    /// TraceEvents (wq/trace.hpp) gathered in RunReport::events on rank 0. Buffered in memory where they
    /// happen and sent with each rank's `done` message, so the run itself sends no extra message.
    bool trace = false;
    /// Observability: record each item's compute time in RunReport::costs on rank 0. Item bodies are
    /// timed one by one anyway; a range body is then called once per item (Range{item, 1}) instead of
    /// once per chunk, so that each item's time is its own. The costs travel with `done`, like events.
    bool record_costs = false;
    /// Rank 0 only (not compared across ranks): called by the coordinator as results arrive, with the
    /// items delivered so far and the total, at most once per progress_interval_s, and always once when
    /// the last result has arrived (done == total). It runs one call at a time, between the sink's
    /// calls; what it throws aborts the run like a body's exception.
    std::function<void(std::size_t done, std::size_t total)> on_progress;
    /// Rank 0 only: the least time between two on_progress calls (the last is always made); >= 0.
    double progress_interval_s = 0.1;

    /// How many times an item whose body throws is computed again before the run is aborted (with
    /// the body's error, as with 0, the default). A retry goes to another rank than the one that
    /// failed, when there is one; the items of the failed chunk that had not been sent go with it.
    /// RunReport::retries names each retried item. For bodies that fail now and then (a node's
    /// scratch disk, a flaky service), not for bugs: a deterministic error fails every attempt.
    int retries = 0;

    /// Resume after a killed run: if not empty, rank 0 appends every delivered piece of results to an
    /// append-only journal at this path (a header with the run's identity, then records of item range,
    /// result bytes and checksum), so that a later run can pick up where this one was stopped. Without
    /// `resume` the file is created anew (emptied if it exists). A journal that cannot be created is a
    /// wq::ConfigError on every rank before any work; a write that fails later aborts the run with an
    /// error naming the file. Every rank must agree on whether there is a journal (the path itself
    /// matters only on rank 0).
    std::string journal;
    /// How often, at most, delivered results wait in memory before the journal is flushed to the file
    /// (the coordinator looks whenever it handles a message, and at the end of the run); > 0.
    double journal_flush_s = 1.0;
    /// With `journal`: continue that journal. Its complete, checksum-valid records are replayed to the
    /// sink first (RunReport::replayed_items counts their items), and the run computes only the items
    /// they lack, with any strategy; a torn or corrupt tail is cut off with a warning
    /// (RunReport::journal_warning, also printed on stderr). A missing journal, or one written for
    /// another item count or another Options::fingerprint or result type, is a wq::ConfigError on every
    /// rank naming what differs. With resume, RunReport::costs is indexed by the caller's items but
    /// holds only the items this run computed, and the trace's ranges count the run's items (only
    /// the missing ones, in order).
    bool resume = false;

    /// Re-issue of outstanding work (after rDLB: A. Mohammed, A. Cavelan and F. M. Ciorba, "rDLB: A
    /// Novel Approach for Robust Dynamic Load Balancing of Scientific Applications with Parallel
    /// Independent Tasks", HPCS 2019, arXiv:1905.08073): once a computing rank has nothing left to do
    /// and items are still out on other ranks, rank 0 hands it copies of the oldest of them, in item
    /// order. The first result of an item to reach rank 0 is delivered; later copies are dropped
    /// before the sink and the journal, and the rank still computing one is told to stop at its next
    /// item. So a stalled, slow or dead rank costs only the items it held, and delivery stays
    /// exactly-once and bit-identical. An item may then be *computed* twice: on by default, since libwq
    /// already requires bodies to be pure for its results to be reproducible; turn it off for bodies
    /// with side effects (files written, counters bumped).
    bool reissue = true;
    /// Once every result is delivered, how long rank 0 waits for a rank that has not said it is done
    /// and has sent nothing for this long, before it ends the run without it (RunReport::left_behind
    /// names such ranks; a rank that wakes later learns the run is over and returns without error).
    /// > 0.
    double silent_rank_s = 2.0;

    /// Rank 0 only (not compared across ranks): the memory of the loop this call belongs to, when an
    /// outer loop (time steps) calls wq::map over the same items again and again (wq/loop_history.hpp). Pass
    /// the same history to every call of the loop: chunk policy "awf" carries its weights in it, and
    /// strategy "auto" the cost map it simulates. Null (the default): every call stands alone.
    std::shared_ptr<LoopHistory> loop;
    /// Strategy "auto" only (wq/auto_strategy.hpp), rank 0 only: the most time choosing may take, as a
    /// fraction of the run's predicted length (the cost map's total over the ranks' speeds). If the
    /// simulations would take longer, fewer candidates are simulated, or none and the default is used,
    /// with a warning. In (0, 1].
    double auto_budget = 0.01;
};

}  // namespace wq
