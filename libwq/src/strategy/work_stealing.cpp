// work_stealing: receiver-initiated load balancing without a master handing out work. Every rank starts
// with its static block (as static_block) and computes it from the front, one item at a time, so that
// results stream to rank 0 and a steal request waits at most one item. A rank that runs dry asks a
// victim (steal_victim.hpp says which) for work, and the victim answers with the back half of the items
// it has not started (the report: take work "from the back" of the slowest process). A stolen
// range becomes the thief's own and can be stolen from in turn. Every wait also answers steal requests
// (with nothing when this rank has nothing), so no thief waits for a rank that is idle or finished.
//
// Termination: credit recovery (F. Mattern, "Global quiescence detection based on credit distribution
// and recovery", Information Processing Letters 30(4), 1989, pp. 195-200; compare S.-T. Huang,
// "Detecting termination of distributed computations by external agents", ICDCS 1989). The total
// credit is the N items; a steal moves credit with the range and loses none, and each computed item
// returns its credit to rank 0 with its result. Credits are whole items, so unlike Huang's halved
// fractions they never underflow. The coordinator, which sees every result anyway (on_result), knows
// the work is done when all N have come back, and sends `terminate`.
//
// Before the first steal, one round: each worker sends `ready` when its work() begins, and the
// coordinator answers every rank with `start` once all are ready. Without it a fast rank could ask a
// rank whose worker has not yet taken the engine's `go` out of its mailbox, and the request would be
// taken for a broken handshake. Until `start` a worker computes its block but does not steal.
//
// Terminate alone would leave steal requests in flight: a thief that has not yet seen terminate may
// ask a rank that already has. So there is a second round: a worker that has seen terminate and has
// the reply to its last request (a thief has at most one request in flight) sends `quiet`; once every
// rank is quiet, every request ever sent has been answered and its reply consumed, and the coordinator
// sends `release`. A worker answers requests (with nothing) until released, then returns: no message
// of the strategy is left unreceived, as core/messages.hpp promises. The rounds cost 5P messages
// a run, beside one request and one reply per steal.
//
// Races, and why they are harmless:
//  - a request crossing terminate: the victim answers it whenever it arrives, before its release,
//    and the thief waits for that reply before it is quiet;
//  - two thieves on one victim: requests are answered one at a time, each splitting what is left;
//  - a victim stealing while being stolen from: a thief has nothing, so it answers "nothing"
//    while it waits for its own reply, and two idle ranks asking each other both get "nothing";
//  - terminate before start (all items done before every rank was ready): the worker stops at once;
//    start still reaches it before release, both from the coordinator, in order;
//  - terminate while work is left: impossible, every item is delivered before terminate is sent, so
//    a rank that gets terminate with items in hand is a protocol bug and is reported as one.
//
// A victim that does not answer (Options::reissue; a stopped or swapping rank, docs/DESIGN.md): a
// live victim answers between its items, so a thief waits for a reply at most WorkerContext::
// patience(), three times the longest item it has measured itself. Then it counts the victim as
// silent, asks the others instead, and asks the silent one again only once it has heard from it.
// The reply still comes if the victim wakes: its items join the thief's own after those it has
// (a thief has one range it can be robbed of, so these stay its own). When every other rank is
// silent or has nothing, the thief waits, which the engine reports as idle, and the coordinator
// hands it copies of the outstanding items (coordinator.cpp, "Re-issue"): the silent victim's
// items are computed all the same, and `over` ends the run once every item is in, without the
// terminate, quiet and release rounds, which a silent rank could not complete.

#include "work_stealing.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <set>

#include <wq/detail/clock.hpp>

#include "static_share.hpp"
#include "steal_victim.hpp"

namespace wq::detail {
namespace {

// How long a waiting thief sleeps between looks at its mailbox during a back-off pause: the longest a
// request to an idle rank waits for its (empty) answer.
constexpr std::chrono::microseconds kAnswerInterval{100};

void send_to_all(CoordinatorContext& context, Tag tag) {
    for (int worker = 0; worker < context.size(); ++worker) {
        context.send_to_worker(worker, tag, {});
    }
}

// The coordinator's part: the ready/start round, then counts the credit coming back and runs the
// terminate/quiet/release rounds.
class TerminationDetector final : public CoordinatorRole {
public:
    void start(CoordinatorContext& context) override {
        if (context.items() == 0) {
            send_to_all(context, Tag::ws_terminate);  // no credit will come back
        }
    }

    void on_result(CoordinatorContext& context, int /*source*/, Range range,
                   std::span<const std::byte> /*note*/) override {
        if (range.empty())
            return;
        _returned += range.count;
        if (_returned == context.items()) {
            send_to_all(context, Tag::ws_terminate);
        }
    }

    void handle(CoordinatorContext& context, const Message& message) override {
        if (message.tag == tag_value(Tag::ws_ready)) {
            if (++_ready == context.size()) {
                send_to_all(context, Tag::ws_start);
            }
            return;
        }
        if (message.tag != tag_value(Tag::ws_quiet)) {
            unexpected_message("the work_stealing coordinator", message);
        }
        // Every worker's ready precedes its quiet, so when all are quiet all were ready: start has
        // gone out to every rank before the release below.
        if (_returned != context.items()) {
            throw ProtocolError("worker " + std::to_string(message.source) + " was quiet too early");
        }
        if (++_quiet == context.size()) {
            send_to_all(context, Tag::ws_release);
        }
    }

private:
    int _ready = 0;             // ranks whose worker has begun
    std::size_t _returned = 0;  // credit recovered: items whose results were delivered
    int _quiet = 0;             // ranks that sent quiet
};

// One rank's worker.
class StealingWorker {
public:
    explicit StealingWorker(WorkerContext& context)
        : _context(context),
          _own(block_of(context.items(), context.size(), context.rank())),
          _victims(context.rank(), std::max(context.size(), 2), context.options().seed),
          _can_steal(context.size() > 1 && context.items() > 0) {}

    void run() {
        _context.send_to_coordinator(Tag::ws_ready, {});
        // Compute, steal and answer until terminate.
        for (;;) {
            serve();
            if (_own.empty() && !_late.empty()) {  // items of a late reply (see above)
                _own = _late.front();
                _late.pop_front();
            }
            if (_own.empty()) {
                if (_terminated) {
                    break;
                }
                if (_started && _can_steal) {
                    steal();
                } else {
                    handle(_context.wait());  // before start, alone, or no items: wait for start or terminate
                }
                if (_own.empty()) {
                    continue;
                }
                // A stolen range: its first item is started before any request is answered, so that a
                // lone stolen item is not handed on again before it is computed.
            }
            const Range item{_own.first, 1};
            _own = Range{_own.first + 1, _own.count - 1};
            (void)_context.compute(item);
        }
        // Second round: no request of ours is in flight any more; answer others' until released.
        _context.send_to_coordinator(Tag::ws_quiet, {});
        _quiet_sent = true;
        while (!_released) {
            handle(_context.wait());
        }
    }

private:
    // Handles every message already in the mailbox.
    void serve() {
        while (auto message = _context.poll()) {
            handle(*message);
        }
    }

    // Asks one victim for work and waits for its answer, after the back-off pause if one is due.
    void steal() {
        // Every other rank asked in vain (or silent): the engine may have copies for us (see above).
        if (_victims.failures() + 1 >= static_cast<std::size_t>(_context.size()))
            _context.say_idle();
        const auto pause = _victims.pause();
        if (pause.count() > 0) {
            const auto until = Clock::now() + pause;
            for (auto now = Clock::now(); now < until; now = Clock::now()) {
                Clock::sleep_for(std::min<Clock::duration>(until - now, kAnswerInterval));
                serve();
                if (_terminated) {
                    return;
                }
            }
        }
        int victim = _victims.next();
        for (int tries = 1; _silent.count(victim) > 0 && tries < _context.size(); ++tries)
            victim = _victims.next();
        if (_silent.count(victim) > 0) {
            handle(_context.wait());  // every other rank is silent: wait (and so say idle)
            return;
        }
        _context.send_to_worker(victim, Tag::ws_steal_request, {});
        _awaiting_reply = true;
        _asked = victim;
        if (!_context.options().reissue) {
            while (_awaiting_reply) {
                handle(_context.wait());
            }
            return;
        }
        const auto deadline = Clock::now() + _context.patience();
        while (_awaiting_reply) {
            auto message = _context.wait_until(deadline);
            if (!message) {
                // No answer in time: the victim is silent until it speaks; its reply may still come.
                _silent.insert(victim);
                ++_replies_due[victim];
                _awaiting_reply = false;
                return;
            }
            handle(*message);
        }
    }

    void handle(const Message& message) {
        _silent.erase(message.source);  // it speaks
        switch (static_cast<Tag>(message.tag)) {
            case Tag::ws_steal_request:
                answer(message.source);
                return;
            case Tag::ws_steal_reply: {
                if (auto due = _replies_due.find(message.source);
                    due != _replies_due.end() && (!_awaiting_reply || message.source != _asked)) {
                    // The late reply of a victim this thief stopped waiting for.
                    if (--due->second == 0)
                        _replies_due.erase(due);
                    const Range stolen = StealReply::decode(message.payload).stolen;
                    if (stolen.end() > _context.items() || stolen.end() < stolen.first)
                        protocol_bug("a stolen range outside the items");
                    if (!stolen.empty())
                        _late.push_back(stolen);
                    return;
                }
                if (!_awaiting_reply || !_own.empty()) {
                    protocol_bug("an unexpected steal reply");
                }
                const StealReply reply = StealReply::decode(message.payload);
                const Range stolen = reply.stolen;
                const auto victim_kept = reply.kept;
                if (stolen.end() > _context.items() || stolen.end() < stolen.first) {
                    protocol_bug("a stolen range outside the items");
                }
                _awaiting_reply = false;
                _own = stolen;
                if (!stolen.empty()) {
                    _context.trace(TraceKind::steal, stolen, _context.layout().rank_of(message.source),
                                   _context.layout().rank_of(_context.rank()));
                }
                _victims.record(message.source, stolen.count, victim_kept);
                return;
            }
            case Tag::ws_terminate:
                if (!_own.empty() || !_late.empty()) {
                    protocol_bug("terminate while items were left");
                }
                _terminated = true;
                return;
            case Tag::ws_start:
                if (_started) {
                    protocol_bug("a second start");
                }
                _started = true;
                return;
            case Tag::ws_release:
                if (!_quiet_sent) {
                    protocol_bug("release before quiet");
                }
                _released = true;
                return;
            default:
                break;
        }
        protocol_bug("tag " + std::to_string(message.tag));
    }

    // Gives thief `thief` the back half of the items this rank has not started (nothing if none).
    void answer(int thief) {
        const StealSplit split = split_back_half(_own);
        _own = split.kept;
        _context.send_to_worker(thief, Tag::ws_steal_reply,
                                StealReply{split.stolen, split.kept.count}.encode());
    }

    [[noreturn]] void protocol_bug(const std::string& what) const {
        throw ProtocolError("work_stealing on worker " + std::to_string(_context.rank()) + " got " + what +
                            " (a libwq bug)");
    }

    WorkerContext& _context;
    Range _own;  // this rank's items not yet started; thieves take from its back
    VictimSelector _victims;
    bool _can_steal;
    bool _started = false;
    bool _awaiting_reply = false;
    bool _terminated = false;
    bool _quiet_sent = false;
    bool _released = false;
    // Options::reissue: victims that did not answer in time, and the replies still due from them.
    int _asked = -1;                  // the victim of the request awaited
    std::set<int> _silent;            // not to be asked until heard from
    std::map<int, int> _replies_due;  // by victim: requests given up on, still to be answered
    std::deque<Range> _late;          // items of late replies, computed after _own
};

}  // namespace

void WorkStealing::work(WorkerContext& context) { StealingWorker(context).run(); }

std::unique_ptr<CoordinatorRole> WorkStealing::coordinator_role() const {
    return std::make_unique<TerminationDetector>();
}

}  // namespace wq::detail
