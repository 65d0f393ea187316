#pragma once
// Internal: the whole wire format of libwq in one place. Every message of the engine and of every
// strategy is a struct here with its encode() and decode(), and every tag is in the one registry
// below, so that a reviewer sees the protocol at once.
//
// Every message travels in a session (session_transport.hpp): a message of an earlier run that
// arrives late is dropped unread.
//
// The order of an engine run, whatever the strategy:
//   1. every rank's worker sends `hello` (its configuration) to the coordinator on rank 0, which
//      answers every rank with `go`, or with `config_error` if the configurations disagree or one is
//      invalid (then the run ends on all ranks with wq::ConfigError);
//   2. the strategy runs; workers send `result` pieces for what they computed to the coordinator;
//      a piece may carry a note for the strategy's coordinator (master_worker's next request);
//   3. each worker sends `done` (its statistics) when it has finished, and waits for `bye`;
//   4. the coordinator sends `bye` to all when every rank is done.
// With master_worker's groups (Options::group_size > 1), a group's leader relays its members'
// `hello`, `result` and `done` to the coordinator in `relayed` bundles, and their `go` and `bye` from
// it (relay.hpp): rank 0 then handles a few messages per group instead of several per rank.
// With Options::reissue, once the strategy has handed out every item, idle ranks (a `done`, or an
// `idle` from a long wait) get `reissue` copies of undelivered items, answered like retries
// (`retry_result`, `reissue_done`); duplicates are dropped at the coordinator, `drop` tells other
// holders to skip delivered items, and `over`, once every item is in, ends every strategy at its next
// item. Ranks silent for Options::silent_rank_s after that get `left_behind_bye` instead of `bye`,
// and say `gone` when they wake (coordinator.cpp, "Re-issue").
// On an error, the rank that saw it sends `error`; the coordinator sends `abort` to every rank, which
// stops computing, sends `done` unless it has, and waits for `bye` as above. Without re-issue every
// message is answered or expected, so none is left unreceived when a run ends; with it, a run may
// end with strategy messages in flight (`over` cuts the strategies' own ends short) and with a rank
// left behind, and the sessions (session_transport.hpp) drop what arrives late. Either way the
// transport can be used for the next run. The strategies' own orders are described in their files.
//
// Every decode() checks sizes and throws ProtocolError on a truncated or malformed payload.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <wq/range.hpp>
#include <wq/stats.hpp>
#include <wq/trace.hpp>
#include <wq/transport.hpp>

#include "wire.hpp"

namespace wq::detail {

/// Every message tag of libwq. The engine's are below 100; each strategy has its own hundred.
enum class Tag : int {
    // The engine.
    hello = 1,          ///< worker -> coordinator: Hello.
    go = 2,             ///< coordinator -> worker: configurations agree, start; empty, or (a resumed
                        ///< run) the RangeList of the caller's items the run computes (item_map.hpp).
    config_error = 3,   ///< coordinator -> worker: ConfigProblem.
    result = 4,         ///< worker -> coordinator: ResultPiece.
    done = 5,           ///< worker -> coordinator: Done.
    error = 6,          ///< worker -> coordinator: Failure (the body's exception).
    abort = 7,          ///< coordinator -> worker: Failure (origin and text of the error).
    bye = 8,            ///< coordinator -> worker: empty; the run is over.
    failed = 9,         ///< worker -> coordinator: ItemFailed; a body threw and Options::retries > 0.
    retry = 10,         ///< coordinator -> worker: RetryAsk; compute these items again.
    retry_result = 11,  ///< worker -> coordinator: ResultPiece of a retry (not the strategy's).
    retry_done = 12,    ///< worker -> coordinator: RetryDone; a retry is answered (after its results).
    relayed = 13,       ///< group leader -> coordinator: RelayBundle, other ranks' hello, result or
                        ///< done (relay.hpp); their go and bye come back through the leader.
    // Re-issue of outstanding work (Options::reissue; coordinator.cpp, "Re-issue").
    idle = 14,             ///< worker -> coordinator: empty; waiting, with nothing to compute.
    reissue = 15,          ///< coordinator -> worker: CopyAsk; compute a copy of these items.
    reissue_done = 16,     ///< worker -> coordinator: RetryDone; a reissue is answered.
    drop = 17,             ///< coordinator -> worker: RangeList; delivered from another copy, skip.
    over = 18,             ///< coordinator -> worker: empty; every item is delivered, stop.
    left_behind_bye = 19,  ///< coordinator -> worker: empty; the run ended without this rank.
    gone = 22,             ///< worker -> coordinator: empty; a rank left behind has left the run.

    // Between runs (broadcast.cpp): rank 0's bytes for every rank, such as wq::expand()'s next
    // generation of tasks; no run is in progress, so nothing else is in the worker mailbox.
    shared = 20,          ///< rank 0 -> worker: the bytes.
    shared_failure = 21,  ///< rank 0 -> worker: Failure; rank 0 could not make the bytes.

    // master_worker (master_worker.cpp).
    mw_request = 100,  ///< worker -> master: ChunkAsk, alone (the first 1 + prefetch requests).
    mw_chunk = 101,    ///< master -> worker: ChunkGrant, the next chunk or "no more".
    // master_worker with groups (Options::group_size > 1; group_master.cpp).
    mw_batch_ask = 102,    ///< group leader -> top master: BatchAsk, the group's next batch.
    mw_batch = 103,        ///< top master -> group leader: ChunkGrant, a batch or "no more".
    mw_group_ask = 104,    ///< group member -> its leader's worker: GroupAsk.
    mw_group_chunk = 105,  ///< group leader -> member: ChunkGrant, a chunk of the group's batches or
                           ///< "no more".
    mw_group_leave = 106,  ///< group member -> its leader: empty; every ask of mine is answered.
    mw_group_start = 107,  ///< top master -> member of the group rank 0 leads: empty; ask away.

    // work_stealing (work_stealing.cpp); all empty but ws_steal_reply.
    ws_ready = 200,          ///< worker -> coordinator: this rank's strategy has begun.
    ws_start = 201,          ///< coordinator -> worker: every rank is ready; stealing may begin.
    ws_steal_request = 202,  ///< thief -> victim worker.
    ws_steal_reply = 203,    ///< victim -> thief: StealReply.
    ws_terminate = 204,      ///< coordinator -> worker: every item is computed.
    ws_quiet = 205,          ///< worker -> coordinator: seen terminate, no request in flight.
    ws_release = 206,        ///< coordinator -> worker: every rank is quiet; return.

    // adaptive (adaptive.cpp).
    ad_release = 300,   ///< coordinator -> worker: ReleaseAsk, give up at most k tail items.
    ad_released = 301,  ///< worker -> coordinator: RangeList, the ranges given up (maybe none).
    ad_items = 302,     ///< coordinator -> worker: RangeList, to append to the rank's vector.
    ad_stop = 303,      ///< coordinator -> worker: empty; every item was delivered.
};

/// The tag as the transport carries it.
[[nodiscard]] constexpr int tag_value(Tag tag) noexcept { return static_cast<int>(tag); }
/// True for the tags of strategies, which the engine passes on to them.
[[nodiscard]] constexpr bool is_strategy_tag(int tag) noexcept { return tag >= 100; }
/// The tag's name in error messages ("mw_chunk", or the number of an unknown tag).
[[nodiscard]] std::string tag_name(int tag);

// ---- The engine's messages. ------------------------------------------------------------------------

/// One entry of the configuration a rank announces.
struct Setting {
    std::string key;
    std::string value;
};

/// hello: what this rank found wrong on its own ("" if nothing), and its configuration.
struct Hello {
    std::string problem;
    std::vector<Setting> settings;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static Hello decode(std::span<const std::byte> payload);
};

/// relayed: messages of other ranks, each with its sender and tag, passed on by a group leader.
struct RelayBundle {
    struct Entry {
        int source = -1;
        int tag = 0;
        Bytes payload;
    };
    std::vector<Entry> entries;

    [[nodiscard]] Bytes encode() const;
    /// Checks the sizes only; what the entries may be is the coordinator's business.
    [[nodiscard]] static RelayBundle decode(std::span<const std::byte> payload);
};

/// bye to a group's leader (relay.hpp): how many messages rank 0 sent straight to each of its
/// members, in rank order; passed on to each member as its own count alone. Empty otherwise.
struct Bye {
    std::vector<std::uint64_t> sent;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static Bye decode(std::span<const std::byte> payload);
};

/// config_error: the sentence every rank throws as wq::ConfigError.
struct ConfigProblem {
    std::string text;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static ConfigProblem decode(std::span<const std::byte> payload);
};

/// result: the encoded results of `range` (wq/detail/codec.hpp), and a note for the strategy's
/// coordinator (empty if none). On the wire: the results, the note, then a trailer of u64 first,
/// u64 count and u64 note size, so that the results' own buffer becomes the message without a copy.
/// Decoded as views into the received payload.
struct ResultPiece {
    Range range;
    std::span<const std::byte> note;
    std::span<const std::byte> results;

    /// The message: `results` with the note and the trailer appended in place.
    [[nodiscard]] static Bytes encode(Range range, std::span<const std::byte> note, Bytes results);
    [[nodiscard]] static ResultPiece decode(std::span<const std::byte> payload);
};

/// An item's measured time, as a worker records it for Options::record_costs.
struct MeasuredCost {
    std::uint64_t item = 0;
    double seconds = 0.0;
};

/// done: the rank's statistics, then its trace events and item costs (both empty unless asked for).
struct Done {
    RankStats stats;
    std::vector<TraceEvent> events;
    std::vector<MeasuredCost> costs;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static Done decode(std::span<const std::byte> payload);
};

/// error and abort: the rank where it happened and what it said.
struct Failure {
    int origin = -1;
    std::string text;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static Failure decode(std::span<const std::byte> payload);
};

/// failed: the items of a chunk (or of a retry) that were not computed because the body threw on
/// `item`, the first of them whose body ran and failed; `text` is what it said.
struct ItemFailed {
    Range unit;
    std::size_t item = 0;
    bool from_retry = false;  ///< The unit was a retry: the strategy has counted it already.
    std::string text;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static ItemFailed decode(std::span<const std::byte> payload);
};

/// retry_done: the end of one retry's answer, computed or dropped (after an abort); with what the
/// rank computed for it after its `done` (whose statistics could not hold it), else zeros.
struct RetryDone {
    std::size_t items_after_done = 0;
    double busy_s_after_done = 0.0;
    std::uint64_t result_bytes_after_done = 0;  ///< Bytes of results it sent, after done only.
    std::vector<MeasuredCost> costs;  ///< Options::record_costs: the items' costs, after done only.

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static RetryDone decode(std::span<const std::byte> payload);
};

/// retry: compute `unit` again (its item `item` failed before).
struct RetryAsk {
    Range unit;
    std::size_t item = 0;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static RetryAsk decode(std::span<const std::byte> payload);
};

/// reissue: compute a copy of the items of `span` outside `skip` (items already delivered, in order,
/// inside the span: a span over a fragmented share; reissue_book.hpp).
struct CopyAsk {
    Range span;
    std::vector<Range> skip;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static CopyAsk decode(std::span<const std::byte> payload);
};

// ---- master_worker. --------------------------------------------------------------------------------

/// What a worker measured over one chunk, for the adaptive chunk policies.
struct ChunkTiming {
    std::size_t items = 0;  ///< 0: no chunk measured (a worker's first requests).
    double busy_s = 0.0;
    double sum_sq_item_s = 0.0;  ///< < 0: unknown (a range body timed as a whole).
};

/// mw_request, and the note on a chunk's last result piece: "one more chunk, please", with the
/// measurements of the chunk just computed.
struct ChunkAsk {
    ChunkTiming last;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static ChunkAsk decode(std::span<const std::byte> payload);
};

/// mw_chunk: the answer to one ChunkAsk; an empty range means every item has been handed out.
struct ChunkGrant {
    Range range;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static ChunkGrant decode(std::span<const std::byte> payload);
};

/// One worker's measurements over the chunks it finished since its leader's last BatchAsk.
struct MemberTiming {
    int worker = 0;
    ChunkTiming total;  ///< Summed over those chunks (items > 0).
};

/// mw_batch_ask: a group leader asks for its group's next batch, and passes on what its members
/// measured since its last ask (for the adaptive policies of the top master).
struct BatchAsk {
    std::vector<MemberTiming> members;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static BatchAsk decode(std::span<const std::byte> payload);
};

/// mw_group_ask: a member asks its leader for a chunk; after a chunk (`after_chunk`), with what it
/// measured over it.
struct GroupAsk {
    bool after_chunk = false;
    ChunkTiming last;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static GroupAsk decode(std::span<const std::byte> payload);
};

// ---- work_stealing. --------------------------------------------------------------------------------

/// ws_steal_reply: the stolen range (maybe empty) and how many items the victim kept.
struct StealReply {
    Range stolen;
    std::uint64_t kept = 0;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static StealReply decode(std::span<const std::byte> payload);
};

// ---- adaptive. -------------------------------------------------------------------------------------

/// ad_release: give up at most `count` items from the tail of your vector.
struct ReleaseAsk {
    std::uint64_t count = 0;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static ReleaseAsk decode(std::span<const std::byte> payload);
};

/// ad_released and ad_items: a list of ranges.
struct RangeList {
    std::vector<Range> ranges;

    [[nodiscard]] Bytes encode() const;
    [[nodiscard]] static RangeList decode(std::span<const std::byte> payload);
};

}  // namespace wq::detail
