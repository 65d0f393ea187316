// The worker side of a run, on every computing rank: computing ranges and sending their results in
// pieces, and the mailbox as a strategy sees it (control messages handled, an inline coordinator
// given its turns).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>

#include "../util/backoff.hpp"
#include "run_context.hpp"

namespace wq::detail {
namespace {

// How an inline (or dedicated) coordinator waits on rank 0, where nobody else would answer other
// ranks' requests: it yields for 200 us after each message before it sleeps (requests tend to come
// in bursts), and sleeps 200 us at most, the longest a request then waits for it to look.
constexpr std::chrono::microseconds kInlineWaitMax{200};
constexpr std::chrono::microseconds kInlineYieldFor{200};

// A note rides on a chunk's last piece only if that piece is small: every MPI library sends small
// messages eagerly (Open MPI's shared memory up to 4 KB), while a large one completes only when this
// rank enters MPI again, perhaps a whole chunk later, and the note (master_worker's next request)
// must not wait for that. A large last piece is preceded by the note alone.
constexpr std::size_t kPiggybackBytes = 2048;

}  // namespace

// Sends a range's pieces to the coordinator as the compute function makes them. The last piece
// carries the strategy's note (master_worker's next request) if it is small; before a large last
// piece the note goes alone (kPiggybackBytes says why).
class WorkerContext::ResultSender final : public PieceSink {
public:
    /// `retry`: the pieces of a retry (Tag::retry_result), which the strategy does not see.
    ResultSender(WorkerContext& context, const NoteFn& note, Range range, bool retry = false)
        : _context(context), _note(note), _sent_end(range.first), _retry(retry) {}

    /// The end of the pieces sent (or held) so far: the items before it are computed.
    [[nodiscard]] std::size_t sent_end() const noexcept { return _sent_end; }
    /// The next call of the body computes `part` (a run of the unit's items not delivered
    /// elsewhere; compute_kept()).
    void begin_part(Range part) {
        _sent_end = std::max(_sent_end, part.first);
        _part_end = part.end();
    }

    [[nodiscard]] std::size_t max_bytes() const override { return _context._options.max_message_bytes; }

    void piece(Range range, Bytes bytes, bool last) override {
        if (_last) {  // the end of an earlier part of the unit: not the unit's last piece after all
            send(_last->range, std::move(_last->bytes), {});
            _last.reset();
        }
        if (!range.empty())
            _sent_end = std::max(_sent_end, range.end());
        if (!last || !_note) {
            send(range, std::move(bytes), {});
            return;
        }
        _last = Held{range, std::move(bytes)};
    }

    void between_items() override {
        _context.pump_coordinator();
        if (_context._between_items)
            _context._between_items();
    }

    [[nodiscard]] std::size_t max_items_per_call() const override {
        return (_context._pump != nullptr && _context._pump->needs_waiting_turns()) || _context._between_items
                   ? 1
                   : PieceSink::max_items_per_call();
    }

    bool stop_requested() override { return _context.stop_before(_sent_end, _part_end); }

    // Sends the last piece with the note made from the chunk's `timing`; without a last piece (after
    // a failure, or when the unit's last items were delivered from another copy), the note alone.
    void finish(const ChunkTiming& timing) {
        if (!_last) {
            if (_note)
                send(Range{_sent_end, 0}, {}, _note(timing));
            return;
        }
        const Bytes note = _note(timing);
        if (_last->bytes.size() > kPiggybackBytes) {
            send(Range{_last->range.first, 0}, {}, note);
            send(_last->range, std::move(_last->bytes), {});
        } else {
            send(_last->range, std::move(_last->bytes), note);
        }
        _last.reset();
    }

    // The body failed: the chunk ends without its last piece.
    void failed() { _failed = true; }

private:
    struct Held {
        Range range;
        Bytes bytes;
    };

    void send(Range range, Bytes bytes, std::span<const std::byte> note) {
        // At most one piece in the transport besides this one: a worker that computes faster than
        // rank 0 takes its results must not pile them up.
        _context._transport.wait_for_sends_below(_context._options.max_message_bytes);
        RankStats& stats = _context._stats;
        stats.result_bytes += bytes.size();
        Bytes message = ResultPiece::encode(range, note, std::move(bytes));
        stats.largest_message_bytes = std::max<std::uint64_t>(stats.largest_message_bytes, message.size());
        if (_retry)  // a retry's answer goes straight to rank 0, as its ask came
            _context.send_to_coordinator(Tag::retry_result, std::move(message));
        else
            _context.send_up(Tag::result, std::move(message));
    }

    WorkerContext& _context;
    const NoteFn& _note;
    std::optional<Held> _last;  // the last piece, held until the chunk's timing is known (only with a note)
    std::size_t _sent_end;
    std::size_t _part_end = 0;
    bool _retry;
    bool _failed = false;
};

// A resumed run's pieces: the body's ranges are the caller's items, the coordinator's the run's.
// Only the piece that ends the run's range is the last.
class RunItemsSink final : public PieceSink {
public:
    RunItemsSink(PieceSink& sender, const ItemMap& map, bool ends_range)
        : _sender(sender), _map(map), _ends_range(ends_range) {}
    [[nodiscard]] std::size_t max_bytes() const override { return _sender.max_bytes(); }
    void piece(Range range, Bytes bytes, bool last) override {
        _sender.piece(range.empty() ? Range{} : _map.to_run(range), std::move(bytes), last && _ends_range);
    }
    void between_items() override { _sender.between_items(); }
    [[nodiscard]] std::size_t max_items_per_call() const override { return _sender.max_items_per_call(); }
    bool stop_requested() override { return _sender.stop_requested(); }

private:
    PieceSink& _sender;
    const ItemMap& _map;
    bool _ends_range;
};

WorkerContext::WorkerContext(Transport& transport, std::size_t items, const Options& options,
                             const ComputeFn& compute, WorkerLayout layout, CoordinatorPump* pump)
    : _transport(transport),
      _items(items),
      _options(options),
      _compute(compute),
      _layout(layout),
      _pump(pump),
      _relay(transport, options, layout),
      _trace(options.trace, transport.rank(), 0) {
    _stats.rank = transport.rank();
}

ChunkTiming WorkerContext::compute(Range range, const NoteFn& note) {
    const auto start = Clock::now();
    RangeTiming timing;
    if (_options.record_costs) {
        _item_s.clear();
        timing.item_s = &_item_s;
    }
    _idle_sent = false;  // busy with the strategy's work: a later wait is a new idle spell
    ResultSender sender(*this, note, range);
    std::size_t lost = 0;
    const std::size_t computed = compute_kept(range, timing, sender, /*from_retry=*/false, lost);
    // Only the items computed: the adaptive policies learn the cost per item from it.
    ChunkTiming chunk{computed, std::chrono::duration<double>(Clock::now() - start).count(), 0.0};
    // Range bodies timed as a whole: assume equal items, the least variance the total allows.
    chunk.sum_sq_item_s =
        timing.sum_sq_item_s >= 0.0
            ? timing.sum_sq_item_s
            : static_cast<double>(computed) *
                  std::pow(chunk.busy_s / static_cast<double>(std::max<std::size_t>(computed, 1)), 2);
    sender.finish(chunk);
    if (computed > 0)
        _longest_item_s = std::max(_longest_item_s, chunk.busy_s / static_cast<double>(computed));

    const auto end = Clock::now();
    _trace.record(TraceKind::chunk, start, end, range, -1, -1);
    take_costs(range);
    _stats.items += computed;
    _stats.chunks += 1;
    _stats.busy_s += chunk.busy_s;
    pump_coordinator();
    return chunk;
}

std::size_t WorkerContext::compute_kept(Range unit, RangeTiming& timing, ResultSender& sender,
                                        bool from_retry, std::size_t& lost) {
    std::size_t computed = 0;
    std::size_t next = unit.first;
    while (next < unit.end() && !_over) {
        next = next_kept(next, unit.end());
        if (next == unit.end())
            break;
        const Range part{next, next_dropped(next, unit.end()) - next};
        sender.begin_part(part);
        lost = run_body(part, timing, sender, from_retry, unit.end());
        const std::size_t reached = std::max(sender.sent_end(), part.first);
        computed += reached - part.first;
        if (timing.item_s)
            take_costs(Range{part.first, reached - part.first});
        if (lost > 0)
            break;  // the items from the failing one to the unit's end were reported failed
        next = reached;
    }
    return computed;
}

std::size_t WorkerContext::run_body(Range range, RangeTiming& timing, ResultSender& sender, bool from_retry,
                                    std::size_t unit_end) {
    try {
        if (!_map.remapped()) {
            _compute(range, timing, sender);
        } else {
            // The body computes the caller's items; its pieces go out as the run's items again.
            _map.split(range, [&](Range run_items, Range caller_items) {
                RunItemsSink to_run(sender, _map, run_items.end() == range.end());
                _compute(caller_items, timing, to_run);
            });
        }
    } catch (const BodyFailure& failure) {
        if (_options.retries == 0) {
            report_error(failure.what());
            throw Unwind{};
        }
        // The items from the failing one on go back to the coordinator, which has them retried.
        const std::size_t item = _map.remapped() ? _map.to_run(Range{failure.item, 1}).first : failure.item;
        const std::size_t lost = unit_end - sender.sent_end();
        send_to_coordinator(
            Tag::failed,
            ItemFailed{Range{sender.sent_end(), lost}, item, from_retry, failure.what()}.encode());
        sender.failed();
        return lost;
    } catch (const std::exception& e) {
        report_error(e.what());
        throw Unwind{};
    } catch (...) {
        report_error("the body threw an exception that is not a std::exception");
        throw Unwind{};
    }
    return 0;
}

void WorkerContext::take_costs(Range range) {
    for (std::size_t k = 0; k < _item_s.size(); ++k)
        _costs.push_back(MeasuredCost{range.first + k, _item_s[k]});
    _item_s.clear();
}

void WorkerContext::compute_retry(const RetryAsk& ask, bool drop, bool copy) {
    // Whatever happens, the coordinator hears that this retry is answered: it ends the run only
    // when every retry it handed out is, so that no retry's message is left behind.
    RetryDone answer;
    struct Answer {
        WorkerContext& context;
        RetryDone& done;
        Tag tag;
        ~Answer() {
            try {
                context.send_to_coordinator(tag, done.encode());
            } catch (...) {  // a transport failure while unwinding: the run fails on its own
            }
        }
    } answer_when_done{*this, answer, copy ? Tag::reissue_done : Tag::retry_done};
    if (drop)
        return;
    if (ask.unit.end() > _items)
        throw ProtocolError("a retry of items outside the run");
    // A retry may be computed inside wait(), which returns only for a strategy message it takes
    // itself: a between-items hook (a group leader's) must not take that message away meanwhile,
    // so it is off for the retry (found as a hang: a leader served its member's leave inside a
    // retry and then waited for it).
    struct HookOff {
        std::function<void()>& hook;
        std::function<void()> saved;
        explicit HookOff(std::function<void()>& h) : hook(h), saved(std::exchange(h, {})) {}
        HookOff(const HookOff&) = delete;
        HookOff& operator=(const HookOff&) = delete;
        ~HookOff() { hook = std::move(saved); }
    } hook_off{_between_items};
    const auto start = Clock::now();
    RangeTiming timing;
    if (_options.record_costs) {
        _item_s.clear();
        timing.item_s = &_item_s;
    }
    const NoteFn no_note;
    const std::uint64_t bytes_before = _stats.result_bytes;
    ResultSender sender(*this, no_note, ask.unit, /*retry=*/true);
    std::size_t lost = 0;
    const std::size_t computed = compute_kept(ask.unit, timing, sender, /*from_retry=*/true, lost);
    sender.finish(ChunkTiming{});
    // Not noted as dropped: a piece of it may still be dropped at rank 0 whole (results that cannot be
    // cut apart), and then these items are handed out again, maybe to this rank.
    const auto end = Clock::now();
    const double busy_s = std::chrono::duration<double>(end - start).count();
    if (_done_sent) {  // too late for this rank's done: the answer carries the counts and costs
        answer.items_after_done = computed;
        answer.busy_s_after_done = busy_s;
        answer.result_bytes_after_done = _stats.result_bytes - bytes_before;
        answer.costs = std::move(_costs);
        _costs.clear();
        _item_s.clear();
        return;
    }
    _trace.record(TraceKind::chunk, start, end, ask.unit, -1, -1);
    take_costs(ask.unit);
    _stats.items += computed;
    _stats.busy_s += busy_s;
}

// ---- Options::reissue: skipping what another copy delivered ---------------------------------------

void WorkerContext::compute_copy(const CopyAsk& ask, bool drop) {
    // The span's skipped items are delivered: they are skipped as if another copy had delivered them.
    // (A span outside the run is compute_retry's error, answered like any copy.)
    if (!drop && ask.span.end() <= _items) {
        for (const Range& range : ask.skip)
            note_dropped(range);
    }
    compute_retry(RetryAsk{ask.span, ask.span.first}, drop, /*copy=*/true);
}

void WorkerContext::note_dropped(Range range) {
    if (range.empty())
        return;
    std::size_t first = range.first;
    std::size_t end = range.end();
    // Merge with the runs it touches, so that the map stays a list of disjoint runs.
    auto it = _dropped.upper_bound(first);
    if (it != _dropped.begin()) {
        auto before = std::prev(it);
        if (before->second >= first) {
            first = before->first;
            end = std::max(end, before->second);
            it = _dropped.erase(before);
        }
    }
    while (it != _dropped.end() && it->first <= end) {
        end = std::max(end, it->second);
        it = _dropped.erase(it);
    }
    _dropped.emplace(first, end);
}

bool WorkerContext::dropped(std::size_t item) const {
    auto it = _dropped.upper_bound(item);
    if (it == _dropped.begin())
        return false;
    return std::prev(it)->second > item;
}

std::size_t WorkerContext::next_kept(std::size_t item, std::size_t end) const {
    auto it = _dropped.upper_bound(item);
    if (it != _dropped.begin() && std::prev(it)->second > item)
        item = std::prev(it)->second;  // inside a dropped run: its end
    return std::min(item, end);
}

std::size_t WorkerContext::next_dropped(std::size_t item, std::size_t end) const {
    if (dropped(item))
        return item;
    auto it = _dropped.upper_bound(item);
    return it == _dropped.end() ? end : std::min(it->first, end);
}

bool WorkerContext::stop_before(std::size_t next, std::size_t end) {
    if (!_options.reissue)
        return false;
    // A group leader's between-items hook looks at the mailbox after every item anyway
    // (poll_strategy() takes drops and over on the way); others look at most once a millisecond.
    if (!_between_items) {
        const auto now = Clock::now();
        if (now - _last_look >= std::chrono::milliseconds(1)) {
            _last_look = now;
            while (auto message = receive_now()) {
                if (message->tag == tag_value(Tag::drop)) {
                    take_drop(*message);
                    continue;
                }
                if (message->tag == tag_value(Tag::over))
                    _over = true;
                _set_aside.push_back(std::move(*message));  // for the next poll(), in order
            }
        }
    }
    return _over || next_dropped(next, end) < end;
}

Clock::duration WorkerContext::patience() const {
    const auto measured =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(3.0 * _longest_item_s));
    return std::max<Clock::duration>(measured, kLeastPatience);
}

std::optional<Message> WorkerContext::filter(Message message) {
    if (message.tag == tag_value(Tag::retry)) {
        compute_retry(RetryAsk::decode(message.payload));
        return std::nullopt;
    }
    if (message.tag == tag_value(Tag::reissue)) {
        compute_copy(CopyAsk::decode(message.payload), /*drop=*/_over);
        return std::nullopt;
    }
    if (message.tag == tag_value(Tag::drop)) {
        take_drop(message);
        return std::nullopt;
    }
    if (message.tag == tag_value(Tag::over)) {
        _over = true;
        throw Unwind{};  // the strategy's work is done: every item was delivered
    }
    if (message.tag == tag_value(Tag::bye) || message.tag == tag_value(Tag::left_behind_bye)) {
        // The run ended while this rank was still at its strategy's work (it had not answered, or
        // its leader had not): the end of the run takes it from here.
        _over = true;
        _set_aside.push_front(std::move(message));
        throw Unwind{};
    }
    if (message.tag == tag_value(Tag::abort)) {
        if (!_abort_seen) {
            _abort_seen = true;
            const Failure failure = Failure::decode(message.payload);
            _abort_text = "rank " + std::to_string(failure.origin) + ": " + failure.text;
        }
        throw Unwind{};
    }
    if (!is_strategy_tag(message.tag))
        throw ProtocolError("unexpected " + tag_name(message.tag) + " in a worker's mailbox");
    message.source = _layout.worker_of(message.source);
    return message;
}

std::optional<Message> WorkerContext::receive_now() {
    for (;;) {
        auto message = _transport.try_receive(Mailbox::worker);
        if (!message) {
            _relay.flush();
            return std::nullopt;
        }
        if (message->source == 0 && _transport.rank() != 0)
            ++_from_rank_0;
        if (!_relay.take(*message)) {
            // What is due goes before the caller acts on an engine message, which may end the run
            // (bye). Not before a strategy message: the bundle grows until the mailbox is empty,
            // and every wait begins with an empty mailbox.
            if (!is_strategy_tag(message->tag))
                _relay.flush();
            return message;
        }
    }
}

std::optional<Message> WorkerContext::poll() {
    pump_coordinator();
    if (!_set_aside.empty()) {
        Message message = std::move(_set_aside.front());
        _set_aside.pop_front();
        return filter(std::move(message));
    }
    auto message = receive_now();
    if (!message)
        return std::nullopt;
    return filter(std::move(*message));
}

std::optional<Message> WorkerContext::poll_strategy() {
    // Once a control message is set aside, the mailbox waits for poll(): what came after it stays
    // behind it.
    if (!_set_aside.empty())
        return std::nullopt;
    for (;;) {
        auto message = receive_now();
        if (!message)
            return std::nullopt;
        if (message->tag == tag_value(Tag::drop)) {  // acted on at once: the next item may be one
            take_drop(*message);
            continue;
        }
        if (!is_strategy_tag(message->tag)) {
            if (message->tag == tag_value(Tag::over))
                _over = true;
            _set_aside.push_back(std::move(*message));
            return std::nullopt;
        }
        message->source = _layout.worker_of(message->source);
        return message;
    }
}

Message WorkerContext::next_message(bool soon) {
    for (;;) {
        if (auto message = next_message_until(Clock::time_point::max(), soon))
            return std::move(*message);
    }
}

std::optional<Message> WorkerContext::next_message_until(Clock::time_point deadline, bool soon) {
    if (!_set_aside.empty()) {
        Message message = std::move(_set_aside.front());
        _set_aside.pop_front();
        return message;
    }
    if (!_pump || !_pump->needs_waiting_turns()) {
        // Nothing is held for the coordinator while this rank waits: receive_now() sends it on.
        for (;;) {
            if (auto message = receive_now())
                return message;
            const auto now = Clock::now();
            if (now >= deadline)
                return std::nullopt;
            const auto wait_for =
                deadline == Clock::time_point::max()
                    ? std::chrono::microseconds(std::chrono::seconds(1))
                    : std::chrono::duration_cast<std::chrono::microseconds>(deadline - now) +
                          std::chrono::microseconds(1);
            std::optional<Message> message;
            if (soon) {
                Backoff backoff(kSoonMaxSleep);
                while (!(message = _transport.try_receive(Mailbox::worker)) && Clock::now() < deadline &&
                       Clock::now() - backoff.start() < wait_for)
                    backoff.pause();
            } else {
                message = _transport.receive_for(Mailbox::worker, wait_for);
            }
            if (!message)
                continue;
            if (message->source == 0 && _transport.rank() != 0)
                ++_from_rank_0;
            if (!_relay.take(*message)) {
                if (!is_strategy_tag(message->tag))
                    _relay.flush();
                return message;
            }
        }
    }
    Backoff backoff(kInlineWaitMax, kInlineYieldFor);
    for (;;) {
        if (_pump->pump())
            backoff.reset();
        if (auto message = receive_now())
            return message;
        if (Clock::now() >= deadline)
            return std::nullopt;
        backoff.pause();
    }
}

std::optional<Message> WorkerContext::wait_until(Clock::time_point deadline) {
    for (;;) {
        auto message = next_message_until(deadline);
        if (!message)
            return std::nullopt;
        if (auto strategy_message = filter(std::move(*message)))
            return strategy_message;
    }
}

Message WorkerContext::wait() {
    for (;;) {
        std::optional<Message> message;
        if (_options.reissue && !_idle_sent && !_done_sent && _layout.worker_of(_transport.rank()) >= 0) {
            // A wait longer than a peer's answer takes: say so, so that the coordinator may hand
            // this rank a copy of outstanding work (computed in filter() below, inside the wait).
            message = next_message_until(Clock::now() + patience());
            if (!message) {
                _idle_sent = true;
                send_to_coordinator(Tag::idle, {});
                continue;
            }
        } else {
            message = next_message();
        }
        if (auto strategy_message = filter(std::move(*message)))
            return std::move(*strategy_message);
    }
}

void WorkerContext::report_error(std::string_view text) {
    if (_error_reported)
        return;
    _error_reported = true;
    send_to_coordinator(Tag::error, Failure{_transport.rank(), std::string(text)}.encode());
}

void unexpected_message(std::string_view who, const Message& message) {
    throw ProtocolError(std::string(who) + " got an unexpected " + tag_name(message.tag));
}

}  // namespace wq::detail
