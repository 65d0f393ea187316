#pragma once
// Internal: what a strategy sees of a run. A strategy's worker side gets a WorkerContext on every
// computing rank's calling thread; its coordinator side (if any) gets a CoordinatorContext wherever
// rank 0's coordinator runs. The two never share state except through messages.
//
// Strategies count in workers, not ranks: worker w is rank w + offset, where the offset is 1 when
// rank 0 only coordinates (CoordinatorMode::dedicated) and 0 otherwise. The contexts translate, so
// a strategy's code is the same either way.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <wq/chunk_policy.hpp>
#include <wq/detail/clock.hpp>
#include <wq/detail/engine.hpp>
#include <wq/error.hpp>

#include "item_map.hpp"
#include "messages.hpp"
#include "relay.hpp"
#include "trace_buffer.hpp"
#include "worker_layout.hpp"

namespace wq::detail {

/// Thrown inside a strategy's worker to leave it when the run is being aborted; caught by the engine.
struct Unwind {};

/// Something that does the coordinator's work when asked, by rank 0's worker between its items (and,
/// when nobody else would, while it waits).
class CoordinatorPump {
public:
    virtual ~CoordinatorPump() = default;
    /// Handles every message now in the coordinator's mailbox; true if there was any.
    virtual bool pump() = 0;
    /// True if the coordinator has nobody but rank 0's worker (inline, dedicated): the worker must
    /// keep pumping while it waits. False if a thread of its own looks after it meanwhile.
    [[nodiscard]] virtual bool needs_waiting_turns() const { return true; }
};

class WorkerContext {
public:
    WorkerContext(Transport& transport, std::size_t items, const Options& options, const ComputeFn& compute,
                  WorkerLayout layout, CoordinatorPump* pump);

    /// This worker's number, 0..size()-1.
    [[nodiscard]] int rank() const { return _layout.worker_of(_transport.rank()); }
    /// The number of workers.
    [[nodiscard]] int size() const { return _layout.workers(); }
    /// The run's items (fewer than the caller's if the run was resumed from a journal); strategies
    /// schedule 0..items()-1, and compute() hands the body the caller's items they stand for.
    [[nodiscard]] std::size_t items() const { return _items; }
    /// Engine side, from the coordinator's go: the run's items among the caller's.
    void set_item_map(ItemMap map) {
        _map = std::move(map);
        if (_map.remapped())
            _items = _map.size();
    }
    [[nodiscard]] const Options& options() const { return _options; }

    /// A note for the coordinator, made from the chunk's measurements once it is computed.
    using NoteFn = std::function<Bytes(const ChunkTiming&)>;
    /// Computes `range` with the body, sends its results to rank 0 in pieces (the last one carries
    /// `note`'s bytes, if given) and returns what it measured. If the body throws, reports the error
    /// to the coordinator and throws Unwind.
    ChunkTiming compute(Range range, const NoteFn& note = {});

    /// Computes the items of a retry (Options::retries) and sends their results as retry_result, or
    /// reports them failed again, then retry_done; with `drop` (the run is being aborted) only
    /// retry_done. Called for a retry message, during the strategy or after done. With `copy`, the
    /// same for a copy of outstanding work (Options::reissue), answered with reissue_done.
    void compute_retry(const RetryAsk& ask, bool drop = false, bool copy = false);
    /// A copy of outstanding work (Options::reissue): its span's items outside the skipped ones, as
    /// compute_retry() with `copy`.
    void compute_copy(const CopyAsk& ask, bool drop);
    /// Engine side: this rank's `done` has gone out.
    void done_sent() {
        _done_sent = true;
        _costs.clear();  // they went with done; a copy computed after it sends its own
    }

    /// The next strategy message in this worker's mailbox, if any; its source is a worker number
    /// (-1: the coordinator's rank, when it computes nothing). Throws Unwind on `abort`.
    [[nodiscard]] std::optional<Message> poll();
    /// The next strategy message, waiting for it without spinning. Throws Unwind on `abort`, and
    /// on `over` (Options::reissue: every item was delivered). With Options::reissue, a wait longer
    /// than patience() tells the coordinator that this rank is idle, so that it may get a copy of
    /// outstanding work (computed inside the wait, like a retry).
    [[nodiscard]] Message wait();
    /// The next strategy message if one comes before `deadline` (control messages handled as in
    /// wait(), without its idle notice).
    [[nodiscard]] std::optional<Message> wait_until(Clock::time_point deadline);
    /// How long a wait for a peer's answer may last before the peer counts as not answering: three
    /// times the longest item time this rank has measured, and at least kLeastPatience. A live peer
    /// answers between its items, and items of one loop take alike on every rank (a slow rank makes
    /// a thief ask another victim sooner; nothing is lost, work_stealing.cpp).
    [[nodiscard]] Clock::duration patience() const;
    /// Options::reissue: tells the coordinator that this rank has nothing to compute (once until it
    /// computes its strategy's work again), so that it may be handed copies of outstanding work. A
    /// strategy whose idle ranks do not simply wait (work_stealing's thieves) says so itself.
    void say_idle() {
        if (!_options.reissue || _idle_sent || _done_sent)
            return;
        _idle_sent = true;
        send_to_coordinator(Tag::idle, {});
    }
    /// True once `over` has come (Options::reissue): every item was delivered.
    [[nodiscard]] bool over() const noexcept { return _over; }
    /// Items delivered from another copy (Options::reissue): the `drop`s received so far; compute()
    /// skips them.
    [[nodiscard]] bool dropped(std::size_t item) const;

    void send_to_coordinator(Tag tag, Bytes payload) {
        _transport.send(0, Mailbox::coordinator, tag_value(tag), std::move(payload));
    }
    void send_to_worker(int worker, Tag tag, Bytes payload) {
        _transport.send(_layout.rank_of(worker), Mailbox::worker, tag_value(tag), std::move(payload));
    }
    /// Sends this rank's hello, result piece or done towards the coordinator: to its group's
    /// leader if one relays for it (relay.hpp), else straight to it.
    void send_up(Tag tag, Bytes payload) {
        if (_relay.parent() == 0)
            send_to_coordinator(tag, std::move(payload));
        else
            _transport.send(_relay.parent(), Mailbox::worker, tag_value(tag), std::move(payload));
    }

    /// Records an instant event (Options::trace; nothing otherwise) on this rank's worker thread;
    /// `from` and `to` are ranks (layout().rank_of() turns a worker number into its rank).
    void trace(TraceKind kind, Range range, int from, int to) { _trace.instant(kind, range, from, to); }
    [[nodiscard]] const WorkerLayout& layout() const { return _layout; }
    /// Lets an inline coordinator work; cheap when there is none.
    void pump_coordinator() {
        if (_pump)
            (void)_pump->pump();
    }

    /// For a worker that serves others between its items (a group leader of master_worker):
    /// `serve` is called after every item that compute() computes (a range body is then called one
    /// item at a time), and should take its messages with poll_strategy(). Not called while a retry
    /// is computed (compute_retry() may run inside wait()). Empty: none.
    void set_between_items(std::function<void()> serve) { _between_items = std::move(serve); }
    /// The next strategy message in the mailbox, if any, without handling control messages: a retry
    /// or an abort found on the way is set aside for the next poll() or wait(), since it cannot be
    /// acted on in the middle of an item. For `serve` above.
    [[nodiscard]] std::optional<Message> poll_strategy();

    // Engine side.
    RankStats& stats() { return _stats; }
    /// The events recorded so far; their clock started when the context was made (after `go`).
    [[nodiscard]] std::vector<TraceEvent>& events() { return _trace.events(); }
    /// The items' costs recorded so far (Options::record_costs).
    [[nodiscard]] std::vector<MeasuredCost>& costs() { return _costs; }
    [[nodiscard]] bool abort_seen() const { return _abort_seen; }
    [[nodiscard]] const std::string& abort_text() const { return _abort_text; }
    void report_error(std::string_view text);
    [[nodiscard]] bool error_reported() const { return _error_reported; }
    /// This rank's relay of its group's engine messages (relay.hpp).
    Relay& relay() { return _relay; }
    /// Keeps a retry or abort that arrived before go (possible when go comes through a relay and
    /// they straight from rank 0) for the first poll() or wait() after it.
    void defer(Message message) { _deferred.push_back(std::move(message)); }
    /// After go: the deferred messages go first.
    void release_deferred() {
        _set_aside.insert(_set_aside.begin(), std::make_move_iterator(_deferred.begin()),
                          std::make_move_iterator(_deferred.end()));
        _deferred.clear();
    }
    /// The messages received from rank 0's coordinator so far (bye's count is checked against it).
    [[nodiscard]] std::uint64_t received_from_rank_0() const { return _from_rank_0; }
    /// The next message of any kind in the worker mailbox, if one is there; messages to pass on are
    /// taken by the relay on the way, which sends on what is due once the mailbox is empty.
    std::optional<Message> receive_now();
    /// Handles control messages; returns the message, its source a worker number, if it is for the
    /// strategy.
    std::optional<Message> filter(Message message);
    /// The next message of any kind in the worker mailbox, waiting without spinning while an inline
    /// coordinator works; `soon`: it is due any moment (go, bye), so look more often.
    Message next_message(bool soon = false);
    /// The same, waiting at most until `deadline`.
    std::optional<Message> next_message_until(Clock::time_point deadline, bool soon = false);
    /// Notes items delivered from another copy.
    void note_dropped(Range range);
    /// Notes the items of a `drop` message.
    void take_drop(const Message& drop) {
        for (const Range& range : RangeList::decode(drop.payload).ranges)
            note_dropped(range);
    }
    /// True once this rank was told the run ended without it (left_behind_bye).
    [[nodiscard]] bool left_behind() const noexcept { return _left_behind; }
    void set_left_behind() { _left_behind = true; }
    /// After done: `over` came; copies still asked for are only answered.
    void set_over() { _over = true; }

    /// The least patience(): waits for a peer's answer shorter than this are never given up on.
    static constexpr std::chrono::milliseconds kLeastPatience{20};

private:
    class ResultSender;
    /// Runs the compute function over `range`. If the body throws: with retries on, reports the
    /// items from the failing one on to the coordinator (ItemFailed) and returns how many they are;
    /// otherwise reports the error and throws Unwind. 0 if all went well.
    std::size_t run_body(Range range, RangeTiming& timing, ResultSender& sender, bool from_retry,
                         std::size_t unit_end);
    /// Computes the items of `unit` that were not delivered from another copy, in runs, stopping
    /// at the next item when a drop or `over` arrives. Returns the items computed; `lost` gets the
    /// items reported failed (Options::retries).
    std::size_t compute_kept(Range unit, RangeTiming& timing, ResultSender& sender, bool from_retry,
                             std::size_t& lost);
    /// Between two items: looks at the mailbox now and then for a drop or `over` (others are set
    /// aside for the next poll), and says whether items of [next, end) are no longer needed.
    bool stop_before(std::size_t next, std::size_t end);
    /// The first item at or after `item`, below `end`, not dropped (end if none).
    [[nodiscard]] std::size_t next_kept(std::size_t item, std::size_t end) const;
    /// The first dropped item at or after `item`, below `end` (end if none).
    [[nodiscard]] std::size_t next_dropped(std::size_t item, std::size_t end) const;
    /// Moves the per-item times of `range` just measured into the costs.
    void take_costs(Range range);

    Transport& _transport;
    std::size_t _items;
    const Options& _options;
    const ComputeFn& _compute;
    WorkerLayout _layout;
    CoordinatorPump* _pump;
    Relay _relay;
    std::function<void()> _between_items;
    std::deque<Message> _set_aside;  // control messages poll_strategy() found, for poll() and wait()
    std::deque<Message> _deferred;   // retries and aborts that came before go
    std::uint64_t _from_rank_0 = 0;  // messages received from rank 0 (on ranks other than 0)
    ItemMap _map;
    RankStats _stats;
    TraceBuffer _trace;
    std::vector<MeasuredCost> _costs;
    std::vector<double> _item_s;  // scratch: the per-item times of one range
    bool _abort_seen = false;
    bool _error_reported = false;
    bool _done_sent = false;
    std::string _abort_text;
    // Options::reissue.
    std::map<std::size_t, std::size_t> _dropped;  // first -> end: items delivered from another copy
    bool _over = false;
    bool _left_behind = false;
    bool _idle_sent = false;         // since this rank last computed its strategy's work
    double _longest_item_s = 0.0;    // the longest per-item time measured (a range's mean if timed whole)
    Clock::time_point _last_look{};  // the last look for drops between items
};

class CoordinatorContext {
public:
    CoordinatorContext(Transport& transport, std::size_t items, const Options& options, WorkerLayout layout)
        : _transport(transport),
          _items(items),
          _options(options),
          _layout(layout),
          _trace(options.trace, 0, coordinator_thread),
          _sent_to(static_cast<std::size_t>(transport.size()), 0) {}
    /// The number of workers.
    [[nodiscard]] int size() const { return _layout.workers(); }
    /// The run's items (fewer than the caller's if the run was resumed from a journal).
    [[nodiscard]] std::size_t items() const { return _items; }
    [[nodiscard]] const Options& options() const { return _options; }
    [[nodiscard]] const WorkerLayout& layout() const { return _layout; }
    /// Engine side: the run's items once the journal has been read.
    void set_items(std::size_t items) { _items = items; }
    void send_to_worker(int worker, Tag tag, Bytes payload) {
        note_sent(_layout.rank_of(worker));
        _transport.send(_layout.rank_of(worker), Mailbox::worker, tag_value(tag), std::move(payload));
    }
    /// Engine side: counts a message the coordinator sent to `rank`'s worker mailbox. A rank whose
    /// go and bye come through a relay is told with its bye how many to wait for (relay.hpp).
    void note_sent(int rank) { ++_sent_to[static_cast<std::size_t>(rank)]; }
    [[nodiscard]] std::uint64_t sent_to(int rank) const { return _sent_to[static_cast<std::size_t>(rank)]; }

    /// Records an instant event (Options::trace; nothing otherwise) on the coordinator; `from` and
    /// `to` are ranks (layout().rank_of() turns a worker number into its rank).
    void trace(TraceKind kind, Range range, int from, int to) { _trace.instant(kind, range, from, to); }

    // Engine side.
    /// Starts the events' clock; the engine calls it when it sends `go`.
    void start_clock() { _trace.start_clock(); }
    [[nodiscard]] std::vector<TraceEvent>& events() { return _trace.events(); }

private:
    Transport& _transport;
    std::size_t _items;
    const Options& _options;
    WorkerLayout _layout;
    TraceBuffer _trace;
    std::vector<std::uint64_t> _sent_to;  // by rank: messages sent to its worker mailbox
};

/// A strategy's part on rank 0's coordinator: answers the strategy's own messages. Sources are
/// worker numbers.
class CoordinatorRole {
public:
    virtual ~CoordinatorRole() = default;
    /// Called once, after every rank has said hello and before any strategy message is handled.
    virtual void start(CoordinatorContext& /*context*/) {}
    /// Called for every message with a strategy tag.
    virtual void handle(CoordinatorContext& context, const Message& message) = 0;
    /// Called after the results of `range`, computed by worker `source`, were delivered: the progress
    /// the coordinator sees for free, since every result passes through it. `note` is what the
    /// worker attached to the piece (empty if nothing).
    virtual void on_result(CoordinatorContext& /*context*/, int /*source*/, Range /*range*/,
                           std::span<const std::byte> /*note*/) {}
    /// True once every item has been handed to some worker (Options::reissue copies only what is
    /// out, never what the strategy still has to hand out). Strategies that place every item at
    /// the start (static, work_stealing, adaptive) keep the default.
    [[nodiscard]] virtual bool all_assigned() const { return true; }
};

/// A scheduling strategy. One object per rank; on rank 0 its coordinator role is a separate object
/// so that the worker and coordinator share nothing.
class StrategyImpl {
public:
    virtual ~StrategyImpl() = default;
    /// This rank's worker: computes items through context.compute() until the strategy says it is done.
    virtual void work(WorkerContext& context) = 0;
    /// The coordinator's part, or nullptr if the strategy needs only the engine's result collection.
    [[nodiscard]] virtual std::unique_ptr<CoordinatorRole> coordinator_role() const { return nullptr; }
};

/// Makes the strategy of kind `kind`.
[[nodiscard]] std::unique_ptr<StrategyImpl> make_strategy(StrategyKind kind);

/// Throws ProtocolError for a message a strategy did not expect.
[[noreturn]] void unexpected_message(std::string_view who, const Message& message);

}  // namespace wq::detail
