// The run: where rank 0's coordinator goes (a thread of its own, or the calling thread between
// items), the worker's handshake, its strategy, and the end of the run (done, bye, errors). The
// message order is described in messages.hpp; the coordinator in coordinator.hpp; the worker's
// mailbox in worker.cpp.

#include <algorithm>
#include <chrono>
#include <exception>
#include <iterator>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include <sys/resource.h>

#include <wq/error.hpp>

#include "../util/backoff.hpp"
#include "coordinator.hpp"
#include "handshake.hpp"
#include "run_context.hpp"
#include "session_transport.hpp"

namespace wq::detail {
namespace {

std::uint64_t peak_rss_bytes() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024U;  // Linux reports KiB
}

// CPU time of the calling thread (RUSAGE_THREAD) or the whole process (RUSAGE_SELF), in seconds.
double cpu_s(int who) {
    rusage usage{};
    getrusage(who, &usage);
    const auto seconds = [](const timeval& t) {
        return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}
double thread_cpu_s() { return cpu_s(RUSAGE_THREAD); }

// Where rank 0's coordinator runs, as every rank can tell from the options and its transport. Only
// rank 0's choice between thread and inline matters; dedicated changes the workers' numbering on
// every rank, and the handshake has made sure that every rank asked for the same mode.
CoordinatorMode resolve(CoordinatorMode asked, const Transport& transport) {
    if (asked == CoordinatorMode::automatic ||
        (asked == CoordinatorMode::thread && !transport.supports_threads()))
        return transport.supports_threads() ? CoordinatorMode::thread : CoordinatorMode::inline_;
    if (asked == CoordinatorMode::dedicated && transport.size() < 2)
        return CoordinatorMode::inline_;  // refused by the handshake; it still needs a coordinator
    return asked;
}

// Rank 0's worker's turns at coordinating, timed for RunReport::coordinator_cpu_s: the calls that
// handled messages (a look at an empty mailbox costs a fraction of a microsecond, and timing every
// one would cost more than the look).
class TimedPump final : public CoordinatorPump {
public:
    explicit TimedPump(CoordinatorPump& pump) : _pump(pump) {}
    bool pump() override {
        const auto start = Clock::now();
        const bool any = _pump.pump();
        if (any)
            _spent_s += seconds_since(start);
        return any;
    }
    [[nodiscard]] bool needs_waiting_turns() const override { return _pump.needs_waiting_turns(); }
    [[nodiscard]] double spent_s() const { return _spent_s; }

private:
    CoordinatorPump& _pump;
    double _spent_s = 0.0;
};

// The coordinator on a thread of its own, which rank 0's worker also lends a hand between its items:
// whichever holds the lock handles what is in the mailbox. The thread alone would answer a request
// only when the scheduler runs it (on a busy machine, after rank 0's worker and the others' have had
// their turn); rank 0's worker, often between items anyway, answers at once. Joined on destruction,
// so that an exception on the calling thread cannot leave it running.
class CoordinatorThread final : public CoordinatorPump {
public:
    void start(Coordinator& coordinator) {
        _coordinator = &coordinator;
        _thread = std::thread([this] {
            try {
                run();
            } catch (...) {
                _failure = std::current_exception();
            }
            _cpu_s = thread_cpu_s();
        });
    }
    // Rank 0's worker: handles what is there unless the thread is at it.
    bool pump() override {
        const std::unique_lock lock(_mutex, std::try_to_lock);
        return lock.owns_lock() && _coordinator->pump();
    }
    [[nodiscard]] bool needs_waiting_turns() const override { return false; }
    // Waits for the thread; rethrows what it threw.
    void join() {
        if (_thread.joinable())
            _thread.join();
        if (_failure)
            std::rethrow_exception(std::exchange(_failure, nullptr));
    }
    [[nodiscard]] double cpu_s() const { return _cpu_s; }
    ~CoordinatorThread() override {
        if (_thread.joinable())
            _thread.join();
    }

private:
    void run() {
        Backoff backoff;
        for (;;) {
            bool any = false;
            {
                const std::lock_guard lock(_mutex);
                if (_coordinator->finished())
                    return;
                any = _coordinator->pump();
                backoff.set_max_sleep(_coordinator->answer_due() ? kSoonMaxSleep : Backoff::kDefaultMaxSleep);
            }
            if (any)
                backoff.reset();
            else
                backoff.pause();
        }
    }

    Coordinator* _coordinator = nullptr;
    std::mutex _mutex;  // held by whichever thread is coordinating
    std::thread _thread;
    std::exception_ptr _failure;
    double _cpu_s = 0.0;
};

// Hello, and the coordinator's answer: returns on go (passing it on to the ranks this one relays
// for), throws ConfigError on config_error.
void handshake(Transport& transport, std::size_t items, const Options& options, WorkerContext& context) {
    Bytes hello = Hello{validate(options, transport), settings_of(items, options)}.encode();
    Relay& relay = context.relay();
    // Before go, a worker's mailbox can only hold leftovers of an earlier run on this transport
    // that was aborted while peers were messaging each other (a late steal request, say): no rank
    // sends a strategy message of this run before every rank has been told to go (strategies whose
    // workers message each other synchronise their start after go, as work_stealing does).
    const auto answered = [&](Message answer) {
        if (answer.tag == tag_value(Tag::config_error))
            throw ConfigError(ConfigProblem::decode(answer.payload).text);
        if (answer.tag == tag_value(Tag::go)) {
            if (!answer.payload.empty())
                context.set_item_map(item_map_of(RangeList::decode(answer.payload).ranges, items));
            relay.pass_down(Tag::go, answer.payload);
            context.release_deferred();
            return true;
        }
        constexpr Tag kStraightFromRank0[] = {Tag::retry, Tag::abort, Tag::reissue,        Tag::drop,
                                              Tag::over,  Tag::bye,   Tag::left_behind_bye};
        if (std::any_of(std::begin(kStraightFromRank0), std::end(kStraightFromRank0),
                        [&](Tag tag) { return answer.tag == tag_value(tag); })) {
            context.defer(std::move(answer));  // straight from rank 0, overtaking our go through our leader
            return false;
        }
        if (!is_strategy_tag(answer.tag))
            throw ProtocolError("expected the coordinator's go, got " + tag_name(answer.tag));
        return false;
    };
    if (relay.leads()) {
        // Our hello goes with our members', once theirs are in (relay.hpp): wait for them a while.
        relay.hold_own(Tag::hello, std::move(hello));
        const auto deadline = Clock::now() + kHelloWait;
        Backoff backoff(kSoonMaxSleep);
        while (!relay.hellos_sent()) {
            if (Clock::now() >= deadline) {
                relay.flush(/*force_hellos=*/true);
            } else if (auto message = context.receive_now()) {
                if (answered(std::move(*message)))
                    return;
                backoff.reset();
            } else {
                backoff.pause();
            }
        }
    } else {
        context.send_up(Tag::hello, std::move(hello));
    }
    while (!answered(context.next_message(/*soon=*/true))) {
    }
}

// The strategy's worker; an error is reported to the coordinator, which aborts the run.
void work(const Options& options, WorkerContext& context) {
    try {
        make_strategy(*options.strategy.kind())->work(context);
    } catch (const Unwind&) {
    } catch (const std::exception& e) {
        context.report_error(e.what());
    }
    // After an error, wait for the coordinator's abort so that no strategy message is mistaken for it.
    while (context.error_reported() && !context.abort_seen()) {
        try {
            (void)context.wait();
        } catch (const Unwind&) {
        }
    }
}

// Done, then everything up to bye: late strategy messages and an abort that crossed our done are
// dropped here. Returns the abort's text, if there was one.
std::string finish(Transport& transport, WorkerContext& context, Clock::time_point start,
                   double process_cpu_at_start_s) {
    RankStats& stats = context.stats();
    stats.wall_s = seconds_since(start);
    stats.cpu_s = cpu_s(RUSAGE_SELF) - process_cpu_at_start_s;
    stats.idle_s = std::max(0.0, stats.wall_s - stats.busy_s);
    stats.messages = transport.messages_sent() + 1;  // + the done message itself
    stats.peak_rss_bytes = peak_rss_bytes();
    Bytes done = Done{stats, context.events(), context.costs()}.encode();
    Relay& relay = context.relay();
    if (relay.leads()) {  // with our members' dones, once theirs are in (relay.hpp)
        relay.hold_own(Tag::done, std::move(done));
        relay.flush(/*force_hellos=*/false, /*force_dones=*/context.over());
    } else {
        context.send_up(Tag::done, std::move(done));
    }
    context.done_sent();
    std::string abort_text = context.abort_text();
    // Through a relay, bye says how many messages rank 0 sent us: some may still be on their way.
    std::optional<std::uint64_t> bye_after;
    for (;;) {
        if (bye_after && context.received_from_rank_0() >= *bye_after)
            break;
        Message message = context.next_message(/*soon=*/true);
        if (message.tag == tag_value(Tag::bye)) {
            relay.pass_down(Tag::bye, message.payload);
            bye_after = 0;
            if (relay.parent() != 0 && !message.payload.empty()) {
                const Bye bye = Bye::decode(message.payload);
                if (bye.sent.size() != 1)
                    throw ProtocolError("a relayed bye must hold one count, not " +
                                        std::to_string(bye.sent.size()));
                bye_after = bye.sent.front();
            }
            continue;
        }
        if (message.tag == tag_value(Tag::left_behind_bye)) {
            // The run ended without us (we did not answer for Options::silent_rank_s): what we
            // still send of it is dropped as stale (session_transport.hpp); rank 0 may wait for
            // this word that we have left it (wq::wait_for_left_behind()).
            context.set_left_behind();
            context.send_to_coordinator(Tag::gone, {});
            break;
        }
        if (message.tag == tag_value(Tag::retry) || message.tag == tag_value(Tag::reissue)) {
            // The coordinator hands out retries and copies until every item is in, done or not;
            // after an abort, or once every item is in, they are only answered.
            const bool drop = !abort_text.empty() || !context.abort_text().empty() || context.over();
            try {
                if (message.tag == tag_value(Tag::reissue))
                    context.compute_copy(CopyAsk::decode(message.payload), drop);
                else
                    context.compute_retry(RetryAsk::decode(message.payload), drop);
            } catch (const Unwind&) {  // the retry's failure is reported; the abort will follow
            } catch (const std::exception& e) {
                context.report_error(e.what());
            }
            continue;
        }
        if (message.tag == tag_value(Tag::drop)) {
            context.take_drop(message);
            continue;
        }
        if (message.tag == tag_value(Tag::over)) {
            context.set_over();
            continue;
        }
        if (message.tag == tag_value(Tag::abort) && abort_text.empty()) {
            const Failure failure = Failure::decode(message.payload);
            abort_text = "rank " + std::to_string(failure.origin) + ": " + failure.text;
        }
    }
    // A rank left behind does not wait for its sends: rank 0 may no longer be receiving them (it
    // drops them when it does: they are of an old session). The transport keeps them meanwhile.
    if (!context.left_behind())
        transport.flush();
    return abort_text;
}

}  // namespace

RunReport run_erased(Transport& caller_transport, std::size_t items, const ComputeFn& compute,
                     const DeliverFn& deliver, const Options& options,
                     const ResultEncoding& result_encoding) {
    SessionTransport transport(caller_transport);  // this run's session (session_transport.hpp)
    const int rank = transport.rank();
    const CoordinatorMode mode = resolve(options.coordinator, transport);
    const WorkerLayout layout{mode == CoordinatorMode::dedicated ? 1 : 0, transport.size()};
    const double cpu_at_start_s = thread_cpu_s();

    std::optional<Coordinator> coordinator;
    std::optional<TimedPump> pump;
    CoordinatorThread coordinator_thread;
    if (rank == 0) {
        coordinator.emplace(transport, items, options, deliver, layout, result_encoding);
        if (mode == CoordinatorMode::thread) {
            coordinator_thread.start(*coordinator);
            pump.emplace(coordinator_thread);
        } else {
            pump.emplace(*coordinator);
        }
    }

    WorkerContext context(transport, items, options, compute, layout, pump ? &*pump : nullptr);
    handshake(transport, items, options, context);
    const auto start = Clock::now();
    const double process_cpu_at_start_s = cpu_s(RUSAGE_SELF);
    if (layout.worker_of(rank) >= 0)
        work(options, context);
    std::string abort_text = finish(transport, context, start, process_cpu_at_start_s);

    if (rank != 0) {
        if (!abort_text.empty())
            throw AbortedError("the run was aborted: " + abort_text);
        RunReport report;
        report.ranks.push_back(context.stats());
        report.wall_s = context.stats().wall_s;
        report.coordinator = mode;
        if (context.left_behind())
            report.left_behind.push_back(rank);
        return report;
    }
    coordinator_thread.join();
    CoordinatorOutcome outcome = coordinator->take_outcome();
    if (outcome.error_origin >= 0)
        throw RemoteError(outcome.error_origin, outcome.error_text);
    RunReport report = std::move(outcome.report);
    report.coordinator = mode;
    // The thread's own CPU time, plus what rank 0's worker spent coordinating for it; a dedicated
    // rank's whole; inline, the time spent coordinating between items.
    report.coordinator_thread_cpu_s = mode == CoordinatorMode::thread ? coordinator_thread.cpu_s() : 0.0;
    report.coordinator_cpu_s = mode == CoordinatorMode::thread ? coordinator_thread.cpu_s() + pump->spent_s()
                               : mode == CoordinatorMode::dedicated ? thread_cpu_s() - cpu_at_start_s
                                                                    : pump->spent_s();
    return report;
}

}  // namespace wq::detail
