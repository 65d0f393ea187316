#include "coordinator.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>

#include "handshake.hpp"

namespace wq::detail {

Coordinator::Coordinator(Transport& transport, std::size_t items, const Options& options,
                         const DeliverFn& deliver, WorkerLayout layout, std::string result_encoding)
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
      _result_encoding(std::move(result_encoding)) {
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
    if (_journal && _phase == Phase::running) {
        try {
            _journal->flush_if_due();
        } catch (const std::exception& e) {
            begin_abort(0, e.what());
        }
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
                RankStats& stats = _outcome.report.ranks[static_cast<std::size_t>(message.source)];
                stats.items += done.items_after_done;
                stats.busy_s += done.busy_s_after_done;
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
            default:
                on_strategy_message(message);
        }
    } catch (const std::exception& e) {
        begin_abort(0, e.what());
    }
    // Every rank done and every retry answered (retries are computed after a rank's done, too).
    if (_done_count == _transport.size() && _retries_out == 0)
        finish();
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
    const JournalIdentity identity{_caller_items, _options.fingerprint, _result_encoding};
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
    if (_aborting)
        return;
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
        if (_seen[item])
            throw ProtocolError("item " + std::to_string(item) + " was computed twice");
        _seen[item] = true;
    }
    _delivered += range.count;
    if (!range.empty() && (_deliver || _journal)) {
        const Range caller = _map.to_caller(range);
        if (_deliver)
            _deliver(caller, piece.results);
        if (_journal) {
            _journal->append(caller, piece.results);
            _journal->flush_if_due();
        }
    }
    if (!retry && _role && (!range.empty() || !piece.note.empty()))
        _role->on_result(_context, _layout.worker_of(message.source), range, piece.note);
    if (_options.on_progress)
        report_progress();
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
    Done done = Done::decode(message.payload);
    _outcome.report.ranks[source] = done.stats;
    auto& events = _outcome.report.events;
    events.insert(events.end(), done.events.begin(), done.events.end());
    if (!done.costs.empty())
        _outcome.report.costs.resize(_items);
    for (const MeasuredCost& cost : done.costs) {
        if (cost.item >= _items)
            throw ProtocolError("rank " + std::to_string(message.source) +
                                " sent a cost for an item outside the run");
        _outcome.report.costs[cost.item] = ItemCost{message.source, cost.seconds};
    }
}

void Coordinator::on_strategy_message(const Message& message) {
    if (_aborting)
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

void Coordinator::finish() {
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
    // A rank whose bye comes through its leader may still have messages from us on their way (a
    // retry, an abort): its leader tells it how many we sent it, so that it leaves none behind.
    for (int rank = 0; rank < _transport.size(); ++rank) {
        if (relay_parent(_options, _layout, rank) != 0)
            continue;  // its bye comes through its leader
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

}  // namespace wq::detail
