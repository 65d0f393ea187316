#include "coordinator.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>

#include "handshake.hpp"

namespace wq::detail {

namespace {

// Whether the strategy deals items out one by one, leaving every outstanding segment one item
// (reissue_book.hpp: its copies then span runs of them).
bool deals_items_singly(const Options& options) {
    const auto kind = options.strategy.kind();
    return kind == StrategyKind::static_cyclic || kind == StrategyKind::random;
}

}  // namespace

Coordinator::Coordinator(Transport& transport, std::size_t items, const Options& options,
                         const DeliverFn& deliver, WorkerLayout layout, ResultEncoding result_encoding)
    : _transport(transport),
      _caller_items(items),
      _items(items),
      _options(options),
      _deliver(deliver),
      _layout(layout),
      _context(transport, items, options, layout),
      _hellos(static_cast<std::size_t>(transport.size())),
      _done(static_cast<std::size_t>(transport.size()), false),
      _seen(items, false),
      _result_encoding(std::move(result_encoding)),
      _heard(static_cast<std::size_t>(transport.size()), Clock::now()),
      _idle(static_cast<std::size_t>(transport.size()), false),
      _reissue(
          transport.size(),
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.silent_rank_s)),
          deals_items_singly(options)),
      _reissued(static_cast<std::size_t>(transport.size()), 0),
      _duplicates(static_cast<std::size_t>(transport.size()), 0),
      _after_done_items(static_cast<std::size_t>(transport.size()), 0),
      _after_done_busy_s(static_cast<std::size_t>(transport.size()), 0.0),
      _after_done_bytes(static_cast<std::size_t>(transport.size()), 0),
      _drops(static_cast<std::size_t>(transport.size())) {
    if (options.record_costs && options.reissue)
        _delivered_by.assign(items, -1);
    _outcome.report.ranks.resize(static_cast<std::size_t>(transport.size()));
}

void Coordinator::handle(Message message) {
    handle_one(message);
    _transport.recycle(Mailbox::coordinator, std::move(message.payload));
}

bool Coordinator::pump() {
    bool any = false;
    while (!finished()) {
        auto message = _transport.try_receive(Mailbox::coordinator);
        if (!message)
            break;
        any = true;
        handle(std::move(*message));
    }
    flush_drops();
    if (_journal && _phase == Phase::running) {
        try {
            _journal->flush_if_due();
        } catch (const std::exception& e) {
            begin_abort(0, e.what());
        }
    }
    // What time alone decides: a copy for an idle rank once a holder has been silent long enough,
    // and the end of a run whose last ranks do not answer.
    if (_phase == Phase::running) {
        reissue_to_idle();
        end_if_due();
    }
    return any;
}

CoordinatorOutcome Coordinator::take_outcome() { return std::move(_outcome); }

void Coordinator::handle_one(Message& message) {
    if (_phase == Phase::handshake) {
        if (message.tag != tag_value(Tag::relayed)) {
            on_hello(message);
            return;
        }
        // A leader's bundle of hellos (relay.hpp). Before the configurations are compared, any rank
        // may relay any other's: one whose group size differs may have taken it for its leader.
        // An empty hello is "the same as the relay's own", which comes first in the bundle.
        RelayBundle bundle = RelayBundle::decode(message.payload);
        const Bytes* relays_own = nullptr;
        for (auto& entry : bundle.entries) {
            check_relayed(message.source, entry);
            if (_phase != Phase::handshake)
                throw ProtocolError("rank " + std::to_string(message.source) + " relayed a " +
                                    tag_name(entry.tag) + " after every rank had said hello");
            if (entry.payload.empty() && entry.tag == tag_value(Tag::hello)) {
                if (!relays_own)
                    throw ProtocolError("rank " + std::to_string(message.source) + " relayed rank " +
                                        std::to_string(entry.source) + "'s hello as its own before its own");
                entry.payload = *relays_own;
            }
            if (entry.source == message.source)
                relays_own = &entry.payload;
            Message inner{entry.source, entry.tag, entry.payload};
            on_hello(inner);
        }
        return;
    }
    if (_phase == Phase::finished) {
        throw ProtocolError("the coordinator got " + tag_name(message.tag) + " from rank " +
                            std::to_string(message.source) + " after the run ended");
    }
    heard_from(message.source);
    try {
        switch (static_cast<Tag>(message.tag)) {
            case Tag::result:
                on_result(message);
                break;
            case Tag::retry_result:
                on_result(message, /*retry=*/true);
                break;
            case Tag::failed:
                on_failed(message);
                break;
            case Tag::retry_done: {
                if (_retries_out == 0)
                    throw ProtocolError("rank " + std::to_string(message.source) +
                                        " answered a retry it never got");
                --_retries_out;
                const RetryDone done = RetryDone::decode(message.payload);
                add_after_done(message.source, done);
                break;
            }
            case Tag::done:
                on_done(message);
                break;
            case Tag::relayed:
                on_relayed(message);
                break;
            case Tag::error: {
                Failure failure = Failure::decode(message.payload);
                begin_abort(failure.origin, std::move(failure.text));
                break;
            }
            case Tag::idle:
                set_idle(message.source);
                break;
            case Tag::reissue_done:
                on_reissue_done(message);
                break;
            default:
                on_strategy_message(message);
        }
        reissue_to_idle();
    } catch (const std::exception& e) {
        begin_abort(0, e.what());
    }
    // Every rank done and every retry and copy answered (they are computed after a rank's done, too).
    if (_done_count == _transport.size() && _retries_out == 0 && _copies_out == 0 && _options.reissue &&
        !_aborting && _delivered != _items && _phase == Phase::running) {
        // Every rank is done, but a duplicate piece that could not be cut apart left items
        // outstanding: they go to the idle ranks now.
        _last_reissue_look = Clock::time_point{};
        reissue_to_idle();
    }
    if (_done_count == _transport.size() && _retries_out == 0 && _copies_out == 0)
        finish();
    else
        end_if_due();
}

// Collects every rank's hello and answers go, or config_error to all.
void Coordinator::on_hello(const Message& message) {
    if (message.tag != tag_value(Tag::hello)) {
        throw ProtocolError("rank " + std::to_string(message.source) + " sent " + tag_name(message.tag) +
                            " before the run started: are two runs mixed up?");
    }
    auto& hello = _hellos[static_cast<std::size_t>(message.source)];
    if (hello)
        throw ProtocolError("rank " + std::to_string(message.source) + " said hello twice");
    hello = Hello::decode(message.payload);
    if (++_hello_count < _transport.size())
        return;

    std::vector<Hello> hellos;
    for (auto& h : _hellos)
        hellos.push_back(std::move(*h));
    _outcome.config_problem = check_hellos(hellos);
    Bytes go;
    if (_outcome.config_problem.empty() && !_options.journal.empty()) {
        try {
            go = open_journal();
        } catch (const ConfigError& e) {
            _outcome.config_problem = e.what();
        } catch (const std::exception& e) {  // the sink's, while the journal is replayed
            _outcome.config_problem =
                std::string("while replaying journal ") + _options.journal + ": " + e.what();
        }
    }
    _context.start_clock();  // the coordinator's origin of the trace's time base
    for (int rank = 0; rank < _transport.size(); ++rank) {
        if (_outcome.config_problem.empty()) {
            if (relay_parent(_options, _layout, rank) == 0) {  // the others' comes through their leader
                _context.note_sent(rank);
                _transport.send(rank, Mailbox::worker, tag_value(Tag::go), go);
            }
        } else {
            _transport.send(rank, Mailbox::worker, tag_value(Tag::config_error),
                            ConfigProblem{_outcome.config_problem}.encode());
        }
    }
    if (!_outcome.config_problem.empty()) {
        _phase = Phase::finished;
        return;
    }
    start_run();
}

// Throws ProtocolError unless `entry`, relayed by rank `relay`, is a message a rank may have
// relayed: another rank's hello, result or done; once the run has begun, only of a rank it leads.
void Coordinator::check_relayed(int relay, const RelayBundle::Entry& entry) const {
    const bool relayable = entry.tag == tag_value(Tag::hello) || entry.tag == tag_value(Tag::result) ||
                           entry.tag == tag_value(Tag::done);
    if (!relayable)
        throw ProtocolError("rank " + std::to_string(relay) +
                            " relayed a message that is not relayed: " + tag_name(entry.tag));
    if (entry.source < 0 || entry.source >= _transport.size())
        throw ProtocolError("rank " + std::to_string(relay) + " relayed a message of rank " +
                            std::to_string(entry.source) + ", which does not exist");
    if (_phase != Phase::handshake && entry.source != relay &&
        relay_parent(_options, _layout, entry.source) != relay)
        throw ProtocolError("rank " + std::to_string(relay) + " relayed a " + tag_name(entry.tag) +
                            " of rank " + std::to_string(entry.source) + ", which it does not lead");
}

// A leader's bundle of its members' result pieces or dones (its own done among them), each handled
// as if it had come from its rank.
void Coordinator::on_relayed(const Message& message) {
    RelayBundle bundle = RelayBundle::decode(message.payload);
    for (auto& entry : bundle.entries) {
        check_relayed(message.source, entry);
        heard_from(entry.source);
        const Message inner{entry.source, entry.tag, std::move(entry.payload)};
        if (entry.tag == tag_value(Tag::result))
            on_result(inner);
        else if (entry.tag == tag_value(Tag::done))
            on_done(inner);
        else
            throw ProtocolError("rank " + std::to_string(message.source) +
                                " relayed a hello after the run had begun");
    }
}

// Replays a resumed journal's results to the sink and lays the run's items over the missing ones,
// or starts a new journal; returns the go message's payload. ConfigError if the journal cannot be
// read or written or is another run's; what the sink throws while replaying passes through.
Bytes Coordinator::open_journal() {
    const JournalIdentity identity{_caller_items, _options.fingerprint, _result_encoding.name};
    const auto flush_every = std::chrono::duration<double>(_options.journal_flush_s);
    if (!_options.resume) {
        _journal.emplace(_options.journal, identity, flush_every);
        return {};
    }
    JournalContents contents = read_journal(_options.journal, identity);
    // The journal is cut back and opened for appending before the sink sees a replayed result: a
    // journal that cannot be continued is refused before any work.
    _journal.emplace(_options.journal, contents.valid_end, flush_every);
    if (!contents.warning.empty()) {
        _outcome.report.journal_warning = contents.warning;
        std::fprintf(stderr, "wq: warning: %s\n", contents.warning.c_str());
    }
    std::vector<bool> done(_caller_items, false);
    for (const auto& record : contents.records) {
        if (_deliver)
            _deliver(record.range,
                     std::span<const std::byte>(contents.bytes).subspan(record.offset, record.size));
        std::fill_n(done.begin() + static_cast<std::ptrdiff_t>(record.range.first), record.range.count, true);
        _replayed += record.range.count;
    }
    Bytes().swap(contents.bytes);
    std::vector<Range> missing;
    for (std::size_t item = 0; item < _caller_items;) {
        if (done[item]) {
            ++item;
            continue;
        }
        const std::size_t first = item;
        while (item < _caller_items && !done[item])
            ++item;
        missing.push_back(Range{first, item - first});
    }
    _map = ItemMap(missing);
    _items = _map.size();
    _seen.assign(_items, false);
    if (!_delivered_by.empty())
        _delivered_by.assign(_items, -1);
    _context.set_items(_items);
    _outcome.report.replayed_items = _replayed;
    return RangeList{missing}.encode();
}

// Closes the journal; true if that failed (the run then fails with its error).
bool Coordinator::close_journal() {
    if (!_journal)
        return false;
    bool failed = false;
    try {
        _journal->close();
    } catch (const std::exception& e) {
        failed = true;
        if (_outcome.error_origin < 0) {
            _outcome.error_origin = 0;
            _outcome.error_text = e.what();
        }
    }
    _journal.reset();
    return failed;
}

void Coordinator::start_run() {
    _phase = Phase::running;
    _start = Clock::now();
    try {
        _role = make_strategy(*_options.strategy.kind())->coordinator_role();
        if (_role)
            _role->start(_context);
    } catch (const std::exception& e) {
        begin_abort(0, e.what());
    }
}

// A body failed (Options::retries > 0): the strategy counts the lost items as computed by the
// rank that lost them (it handed them out), and the engine has them computed again, by another
// rank when there is one, or aborts the run once the failing item has used its retries.
void Coordinator::on_failed(const Message& message) {
    if (_aborting || _over_sent)
        return;  // after over, every item is in: nothing to compute again
    const ItemFailed failed = ItemFailed::decode(message.payload);
    if (failed.unit.end() > _items)
        throw ProtocolError("rank " + std::to_string(message.source) +
                            " reported items outside the run as failed");
    const std::size_t caller_item = _map.caller_item(failed.item);
    int& attempts = _attempts[failed.item];
    ++attempts;
    if (attempts > _options.retries) {
        begin_abort(message.source, failed.text + " (item " + std::to_string(caller_item) + ", after " +
                                        std::to_string(_options.retries) + " retr" +
                                        (_options.retries == 1 ? "y" : "ies") + ")");
        return;
    }
    _outcome.report.retries.push_back(RetriedItem{caller_item, message.source, failed.text});
    if (!failed.from_retry && _role)
        _role->on_result(_context, _layout.worker_of(message.source), failed.unit, {});
    // Another computing rank than the one that failed, in turn; the same if it is the only one.
    const int workers = _layout.workers();
    const int from = _layout.worker_of(message.source);
    int to = from;
    if (workers > 1) {
        to = (from + 1 + _next_retry_offset % (workers - 1)) % workers;
        ++_next_retry_offset;
    }
    _context.note_sent(_layout.rank_of(to));
    _transport.send(_layout.rank_of(to), Mailbox::worker, tag_value(Tag::retry),
                    RetryAsk{failed.unit, failed.item}.encode());
    ++_retries_out;
}

void Coordinator::on_result(const Message& message, bool retry) {
    if (_aborting)
        return;
    const ResultPiece piece = ResultPiece::decode(message.payload);
    const Range range = piece.range;
    if (range.end() > _items) {
        throw ProtocolError("rank " + std::to_string(message.source) + " sent results for items outside 0.." +
                            std::to_string(_items));
    }
    for (std::size_t item = range.first; item < range.end(); ++item) {
        if (!_seen[item])
            continue;
        if (!_options.reissue)
            throw ProtocolError("item " + std::to_string(item) + " was computed twice");
        // Another copy came first: these results are dropped before the sink and the journal. The
        // strategy still hears the note (master_worker's next request rides on it).
        if (!retry && _role && !piece.note.empty())
            _role->on_result(_context, _layout.worker_of(message.source), Range{range.first, 0}, piece.note);
        // The piece is cut apart at its items (result_encoding.hpp), so the items no copy brought
        // are kept; a piece that cannot be cut is dropped whole, and those items stay outstanding.
        std::optional<std::vector<std::size_t>> offsets;
        if (piece.results.empty())
            offsets.emplace(range.count + 1, 0);  // no results to cut (for_each)
        else
            offsets = item_offsets(_result_encoding.layout, piece.results, range.count);
        on_duplicate(message.source, range, /*whole=*/!offsets);
        if (!offsets)
            return;
        for (std::size_t first = range.first; first < range.end();) {
            if (_seen[first]) {
                ++first;
                continue;
            }
            std::size_t end = first;
            while (end < range.end() && !_seen[end])
                ++end;
            const Range part{first, end - first};
            const std::size_t from = (*offsets)[first - range.first];
            const std::size_t to = (*offsets)[end - range.first];
            deliver_piece(message.source, part, piece.results.subspan(from, to - from), retry);
            first = end;
        }
        if (_options.on_progress)
            report_progress();
        return;
    }
    deliver_piece(message.source, range, piece.results, retry);
    if (!retry && _role && (!range.empty() || !piece.note.empty()))
        _role->on_result(_context, _layout.worker_of(message.source), range, piece.note);
    if (_options.on_progress)
        report_progress();
}

// The first results of `range` to arrive: to the sink and the journal, and the book of copies told.
void Coordinator::deliver_piece(int source, Range range, std::span<const std::byte> results, bool retry) {
    std::fill_n(_seen.begin() + static_cast<std::ptrdiff_t>(range.first), range.count, true);
    if (!_delivered_by.empty())
        std::fill_n(_delivered_by.begin() + static_cast<std::ptrdiff_t>(range.first), range.count, source);
    _delivered += range.count;
    if (!retry && !range.empty() && _idle[static_cast<std::size_t>(source)]) {
        _idle[static_cast<std::size_t>(source)] = false;  // computing its strategy's work again
        _waiting.erase(source);
    }
    if (_reissue.active() && !range.empty()) {
        _reissue.delivered(range);
        send_drops(source, range, retry);
    }
    if (!range.empty() && (_deliver || _journal)) {
        const Range caller = _map.to_caller(range);
        if (_deliver)
            _deliver(caller, results);
        if (_journal) {
            _journal->append(caller, results);
            _journal->flush_if_due();
        }
    }
}

// Calls on_progress at most once per interval, and for the last result.
void Coordinator::report_progress() {
    const auto now = Clock::now();
    if (_delivered != _items && _last_progress &&
        std::chrono::duration<double>(now - *_last_progress).count() < _options.progress_interval_s) {
        return;
    }
    _last_progress = now;
    _options.on_progress(_replayed + _delivered, _caller_items);
}

// A rank's statistics, and the events and costs it recorded.
void Coordinator::on_done(const Message& message) {
    const auto source = static_cast<std::size_t>(message.source);
    if (_done[source])
        throw ProtocolError("rank " + std::to_string(message.source) + " said done twice");
    _done[source] = true;
    ++_done_count;
    set_idle(message.source);
    Done done = Done::decode(message.payload);
    _outcome.report.ranks[source] = done.stats;
    // What a rank's copies compute after this done comes with their reissue_done (record_costs).
    auto& events = _outcome.report.events;
    events.insert(events.end(), done.events.begin(), done.events.end());
    record_costs(message.source, done.costs);
}

// What `rank` computed for a retry or a copy after its done, whose statistics could not hold it. Kept
// apart until the end: a relayed done may come after the answer, which came straight to us.
void Coordinator::add_after_done(int rank, const RetryDone& done) {
    _after_done_items[static_cast<std::size_t>(rank)] += done.items_after_done;
    _after_done_busy_s[static_cast<std::size_t>(rank)] += done.busy_s_after_done;
    _after_done_bytes[static_cast<std::size_t>(rank)] += done.result_bytes_after_done;
    record_costs(rank, done.costs);
}

// The items' costs measured by `source`; of an item computed more than once (Options::reissue),
// the cost of the copy that was delivered.
void Coordinator::record_costs(int source, const std::vector<MeasuredCost>& costs) {
    if (costs.empty())
        return;
    _outcome.report.costs.resize(_items);
    for (const MeasuredCost& cost : costs) {
        if (cost.item >= _items)
            throw ProtocolError("rank " + std::to_string(source) +
                                " sent a cost for an item outside the run");
        if (!_delivered_by.empty() && _delivered_by[cost.item] != source)
            continue;
        _outcome.report.costs[cost.item] = ItemCost{source, cost.seconds};
    }
}

void Coordinator::on_strategy_message(const Message& message) {
    if (_aborting || _over_sent)
        return;  // the strategy is over; its late messages need no answer
    if (!is_strategy_tag(message.tag) || !_role) {
        throw ProtocolError("the coordinator got an unexpected " + tag_name(message.tag) + " from rank " +
                            std::to_string(message.source));
    }
    // The role counts in workers: the same message, its source a worker number.
    _role->handle(_context, Message{_layout.worker_of(message.source), message.tag, message.payload});
}

void Coordinator::begin_abort(int origin, std::string text) {
    if (_aborting)
        return;
    _aborting = true;
    _outcome.error_origin = origin;
    _outcome.error_text = std::move(text);
    send_abort(origin);
}

void Coordinator::send_abort(int origin) {
    const Bytes abort = Failure{origin, _outcome.error_text}.encode();
    for (int rank = 0; rank < _transport.size(); ++rank) {
        _context.note_sent(rank);
        _transport.send(rank, Mailbox::worker, tag_value(Tag::abort), abort);
    }
}

void Coordinator::finish(const std::vector<int>& left) {
    if (!_aborting && _delivered != _items) {
        _outcome.error_origin = 0;
        _outcome.error_text = "libwq bug: " + std::to_string(_delivered) + " of " + std::to_string(_items) +
                              " items were computed";
    }
    if (close_journal() && !_aborting) {  // also after an abort: what was delivered is kept for the next run
        // The results are all in, but not all on disk: every rank fails, as for an error mid-run.
        send_abort(0);
    }
    if (_map.remapped() && !_outcome.report.costs.empty()) {  // the caller's items, not the run's
        std::vector<ItemCost> costs(_caller_items);
        for (std::size_t item = 0; item < _outcome.report.costs.size(); ++item)
            costs[_map.caller_item(item)] = _outcome.report.costs[item];
        _outcome.report.costs = std::move(costs);
    }
    const auto ranks = static_cast<std::size_t>(_transport.size());
    std::vector<bool> left_behind(ranks, false);
    for (const int rank : left) {
        left_behind[static_cast<std::size_t>(rank)] = true;
        _outcome.report.ranks[static_cast<std::size_t>(rank)].rank = rank;  // no done of its own
        _context.note_sent(rank);
        _transport.send(rank, Mailbox::worker, tag_value(Tag::left_behind_bye), {});
    }
    _outcome.report.left_behind = left;
    for (std::size_t rank = 0; rank < ranks; ++rank) {
        RankStats& stats = _outcome.report.ranks[rank];
        stats.items += _after_done_items[rank];
        stats.busy_s += _after_done_busy_s[rank];
        stats.result_bytes += _after_done_bytes[rank];
        stats.reissued_items = _reissued[rank];
        stats.duplicate_items = _duplicates[rank];
    }
    // A rank whose bye comes through its leader may still have messages from us on their way (a
    // retry, an abort): its leader tells it how many we sent it, so that it leaves none behind.
    for (int rank = 0; rank < _transport.size(); ++rank) {
        if (left_behind[static_cast<std::size_t>(rank)])
            continue;
        const int parent = relay_parent(_options, _layout, rank);
        if (parent != 0) {
            // Its bye comes through its leader, unless the leader was left behind: then from us,
            // after everything else we sent it (one sender, in order).
            if (left_behind[static_cast<std::size_t>(parent)])
                _transport.send(rank, Mailbox::worker, tag_value(Tag::bye), {});
            continue;
        }
        const auto [first, end] = relayed_ranks(_options, _layout, rank);
        Bye bye;
        for (int member = first; member < end; ++member)
            bye.sent.push_back(_context.sent_to(member));
        _transport.send(rank, Mailbox::worker, tag_value(Tag::bye),
                        bye.sent.empty() ? Bytes{} : bye.encode());
    }
    _outcome.report.wall_s = std::chrono::duration<double>(Clock::now() - _start).count();
    std::vector<TraceEvent>& events = _outcome.report.events;
    events.insert(events.end(), _context.events().begin(), _context.events().end());
    std::stable_sort(events.begin(), events.end(),
                     [](const TraceEvent& a, const TraceEvent& b) { return a.start_ns < b.start_ns; });
    _phase = Phase::finished;
}

// ---- Re-issue (Options::reissue) ----------------------------------------------------------------
//
// Once the strategy has handed out every item (CoordinatorRole::all_assigned) and a computing rank is
// idle (it said done, or it said idle from a wait in its strategy), the book (reissue_book.hpp) gives
// it a copy of outstanding work: `reissue`, computed like a retry, inside the rank's strategy or
// after its done, answered with retry_result pieces and reissue_done. The first piece of an item to
// arrive is delivered; a piece with an item already delivered is dropped whole (results of an item
// cannot be cut out of a piece's bytes), and its other items stay outstanding. When a copy's piece
// is delivered, the ranks that may still compute those items are told to `drop` them at their next
// item: the other copy holders, and every rank still at its strategy's work (whoever holds the
// original; the engine does not know which). When every item is in, `over` goes to every rank still
// working, which stops at its next item. Ranks that then stay silent for Options::silent_rank_s are
// left behind: the run ends without their done, and they get left_behind_bye for when they wake.

void Coordinator::heard_from(int rank) { _heard[static_cast<std::size_t>(rank)] = Clock::now(); }

bool Coordinator::holds_work(int rank) const { return !_reissue.held_by(rank).empty(); }

void Coordinator::set_idle(int rank) {
    if (!_options.reissue || _layout.worker_of(rank) < 0)
        return;  // a dedicated rank 0 computes nothing
    _idle[static_cast<std::size_t>(rank)] = true;
    if (!holds_work(rank))
        _waiting.insert(rank);
}

// Counts the items of `range` whose results are dropped: those already delivered, or, when the
// piece cannot be cut apart (`whole`), all of them.
void Coordinator::on_duplicate(int source, Range range, bool whole) {
    std::size_t dropped = range.count;
    if (!whole) {
        dropped = 0;
        for (std::size_t item = range.first; item < range.end(); ++item)
            dropped += _seen[item] ? 1 : 0;
    }
    _duplicates[static_cast<std::size_t>(source)] += dropped;
    _context.trace(TraceKind::duplicate, range, source, -1);
}

void Coordinator::send_drops(int source, Range range, bool from_copy) {
    std::vector<int> to = _reissue.holders_of(range, source);
    if (from_copy) {
        for (int rank = 0; rank < _transport.size(); ++rank) {
            const auto r = static_cast<std::size_t>(rank);
            if (rank != source && !_done[r] && !_idle[r] && _layout.worker_of(rank) >= 0 &&
                std::find(to.begin(), to.end(), rank) == to.end())
                to.push_back(rank);
        }
    }
    // Gathered until the mailbox is empty (pump()): a copy delivered item by item (static_cyclic's
    // spans) would otherwise cost its holder's rank a drop message per item. A drop only saves work,
    // so a late one costs at most a duplicate; a worker looks for them at most once a millisecond.
    for (const int rank : to) {
        auto& pending = _drops[static_cast<std::size_t>(rank)];
        if (!pending.empty() && pending.back().end() == range.first)
            pending.back().count += range.count;
        else
            pending.push_back(range);
    }
}

void Coordinator::flush_drops() {
    for (int rank = 0; rank < _transport.size(); ++rank) {
        auto& pending = _drops[static_cast<std::size_t>(rank)];
        if (pending.empty())
            continue;
        if (_phase == Phase::running && !_aborting) {
            _context.note_sent(rank);
            _transport.send(rank, Mailbox::worker, tag_value(Tag::drop),
                            RangeList{std::move(pending)}.encode());
        }
        pending.clear();
    }
}

void Coordinator::on_reissue_done(const Message& message) {
    const int source = message.source;
    if (!holds_work(source))
        throw ProtocolError("rank " + std::to_string(source) + " answered a copy it never got");
    add_after_done(source, RetryDone::decode(message.payload));
    _reissue.answered(source);
    --_copies_out;
    set_idle(source);
}

void Coordinator::reissue_to_idle() {
    if (!_options.reissue || _phase != Phase::running || _aborting || _over_sent || _waiting.empty() ||
        _delivered == _items)
        return;
    const auto now = Clock::now();
    if (!_reissue.active()) {
        if (_role && !_role->all_assigned())
            return;  // items are still to be handed out: the strategy has work for the idle
        _reissue.begin(_seen);
    }
    // A look that finds nothing to hand out is repeated only every few milliseconds: a copy then
    // waits for a holder's silence, which time alone can change.
    if (now - _last_reissue_look < std::chrono::milliseconds(5) && _last_reissue_look != Clock::time_point{})
        return;
    bool granted = false;
    for (auto it = _waiting.begin(); it != _waiting.end();) {
        const int rank = *it;
        auto grant = _reissue.grant(rank, _heard, now);
        if (!grant) {
            ++it;
            continue;
        }
        granted = true;
        _reissued[static_cast<std::size_t>(rank)] += grant->items;
        _context.note_sent(rank);
        _transport.send(rank, Mailbox::worker, tag_value(Tag::reissue),
                        CopyAsk{grant->span, std::move(grant->skip)}.encode());
        _context.trace(TraceKind::reissue, grant->span, 0, rank);
        ++_copies_out;
        it = _waiting.erase(it);
    }
    _last_reissue_look = granted ? Clock::time_point{} : now;
}

void Coordinator::end_if_due() {
    if (_phase != Phase::running || _delivered != _items || _aborting)
        return;
    const auto now = Clock::now();
    if (!_all_delivered_at) {
        _all_delivered_at = now;
        if (_options.reissue) {
            // Every item is in: whoever still computes stops at its next item.
            _over_sent = true;
            for (int rank = 0; rank < _transport.size(); ++rank) {
                if (_done[static_cast<std::size_t>(rank)] && !holds_work(rank))
                    continue;
                _context.note_sent(rank);
                _transport.send(rank, Mailbox::worker, tag_value(Tag::over), {});
            }
        }
    }
    const auto silent = std::chrono::duration<double>(_options.silent_rank_s);
    std::vector<int> left;
    for (int rank = 0; rank < _transport.size(); ++rank) {
        const auto r = static_cast<std::size_t>(rank);
        if (_done[r] && !holds_work(rank))
            continue;
        const auto since = std::max(_heard[r], *_all_delivered_at);
        if (now - since <= silent)
            return;  // it may still answer
        left.push_back(rank);
    }
    if (left.empty() && (_retries_out == 0 || now - *_all_delivered_at <= silent))
        return;  // handle_one() finishes a run whose ranks all answered
    finish(left);
}

}  // namespace wq::detail
