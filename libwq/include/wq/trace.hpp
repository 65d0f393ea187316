#pragma once
/// @file
/// What happened when, on which rank: the events a run records when Options::trace is set, and a
/// writer for the Chrome Trace Event format (open the file in https://ui.perfetto.dev or
/// chrome://tracing).
///
/// Events are recorded where they happen (the worker of each rank, the coordinator on rank 0) into a
/// vector of these small PODs; nothing is written or sent until the run ends, when each rank appends
/// its events to its `done` message and rank 0 gathers them into RunReport::events.
///
/// The time base: every timestamp is the time since that rank's start of the run on its own
/// clock (wq::detail::Clock: steady_clock, or simulated time under wq::sim). A worker starts its clock when
/// it takes the coordinator's `go` out of its mailbox, the coordinator when it sends `go` (just before rank
/// 0's worker takes it). Rank clocks are therefore aligned to within the one-way latency of `go`
/// (microseconds between ranks on one node, tens of microseconds across a network) plus the clocks' drift
/// over the run (parts per million), which is plenty to see chunks, waits and steals, but not to order events
/// microseconds apart on different ranks.

#include <cstdint>
#include <iosfwd>
#include <string_view>

namespace wq {

struct RunReport;

/// What an event records. Chunks have a duration; the others are instants.
enum class TraceKind : std::uint8_t {
    chunk,     ///< A worker computed items [first, first+count) (the body, injected delays, the send).
    request,   ///< master_worker: a worker (`from`) asked the master for a chunk.
    assign,    ///< master_worker: the master handed [first, first+count) to worker `to`.
    steal,     ///< work_stealing: thief `to` took [first, first+count) from victim `from`.
    reassign,  ///< adaptive: the coordinator moved [first, first+count) from rank `from` to rank `to`.
    reissue,   ///< Options::reissue: the coordinator handed rank `to` a copy of [first, first+count).
    duplicate,  ///< Options::reissue: results of [first, first+count) from rank `from` came after
                ///< another copy's and were dropped.
    // A new kind goes last and replaces duplicate in Done::decode() (messages.cpp), which refuses any
    // kind beyond it.
};

/// The event's name in a trace file: "chunk", "request", "assign", "steal", "reassign", "reissue" or
/// "duplicate".
[[nodiscard]] std::string_view trace_kind_name(TraceKind kind) noexcept;

/// The thread id of events recorded by rank 0's coordinator thread; workers record as thread 0.
inline constexpr int coordinator_thread = 1000;

/// One recorded event. Trivially copyable: events travel to rank 0 as raw bytes.
struct TraceEvent {
    std::int64_t start_ns = 0;     ///< When it began, since the rank's start of the run (see above).
    std::int64_t duration_ns = 0;  ///< How long it took; 0 for instants.
    std::uint64_t first = 0;       ///< The first item of the event's range (0 if it has none).
    std::uint64_t count = 0;       ///< Items in the range (0 if it has none).
    std::int32_t rank = 0;         ///< The rank that recorded it (the trace's pid).
    std::int32_t thread = 0;       ///< 0 for the worker, coordinator_thread for the coordinator (tid).
    std::int32_t from = -1;        ///< The rank giving work, or asking for it (see TraceKind); -1: none.
    std::int32_t to = -1;          ///< The rank getting work (see TraceKind); -1: none.
    TraceKind kind = TraceKind::chunk;
};

/// Writes the report's events as a Chrome Trace Event JSON object: `{"traceEvents":[...]}` with one
/// complete event (`"ph":"X"`) per chunk and one thread-scoped instant event (`"ph":"i"`) per request,
/// assignment, steal and reassignment, `pid` the rank, `tid` the thread, `ts` and `dur` in
/// microseconds and the range and ranks in `args`; plus metadata events naming each rank ("rank R")
/// and thread ("worker", "coordinator"). Events are written in the order of RunReport::events.
void write_chrome_trace(std::ostream& out, const RunReport& report);

}  // namespace wq
