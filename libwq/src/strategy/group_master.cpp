// master_worker with groups (Options::group_size = G > 1): a two-level master, after the
// hierarchical master-worker model of A. Eleliemy and F. M. Ciorba, "Hierarchical Dynamic Loop
// Self-Scheduling on Distributed-Memory Systems Using an MPI+MPI Approach", PDSEC 2019
// (arXiv:1903.09510), where a master per node takes work from a global master and self-schedules it
// within the node.
//
// The workers are split into groups of G consecutive workers (the last one may be smaller); the
// first worker of each group is its leader. With a single master, rank 0 answers one request per
// chunk of every worker, which saturates it at some P when chunks are small. Here:
//  - rank 0's master (BatchMaster) serves only the leaders: a leader asks for its group's next batch
//    (mw_batch_ask) and gets the sum of the chunk policy's next chunks for each of its members,
//    asked of the policy as if each member had asked (so "ss" gives G items, "fixed:K" G*K, GSS about
//    G/P of what remains, and "wf" its members' weights). Batches shrink towards the end as the
//    policy's chunks do, so the groups finish together; a slow group asks less often and so takes
//    fewer batches. The ask carries its members' measurements since the last ask, from which the
//    adaptive policies (AWF, AF) learn each worker's rate as they would with a single master.
//  - the leader's sub-master (GroupServer) splits its batches into chunks for its members with the
//    same policy over the group (its members numbered 0..G-1, "wf" with their weights), under the
//    single master's rule that a worker holds at most one chunk sized by the policy (extra prefetch
//    requests get single items). It asks for the next batch when half of the last one is handed
//    out, at most one ask in flight, so the group rarely waits for rank 0's answer.
//  - the leader computes too: it is a member of its own group, served without messages, and
//    answers its members between its items (a range body is then called item by item).
//  - a member asks nothing before its leader has begun. The engine's `go` reaches a group's members
//    through their leader (core/relay.hpp), which has then begun, and the leader's answers follow
//    its `go` to them; a worker drops strategy messages that arrive before its own `go` (they can
//    only be an earlier aborted run's), so without that a message between two workers could be
//    lost (seen over MPI: a member's ask overtook its leader's `go`). A group led by rank 0 gets
//    its `go` from rank 0's coordinator, in no particular order with rank 0's worker's: there rank 0
//    sends the members mw_group_start when its worker asks for the group's first batch.
//  - members ask their leader (mw_group_ask), one request each way per chunk; when a member has
//    every ask answered and nothing left, it says so (mw_group_leave), and the leader returns once
//    all its members have left and it has nothing left itself: no strategy message is left
//    unreceived.
//
// Results, hellos and dones reach rank 0 through the leaders too (core/relay.hpp): rank 0 handles
// a few messages per group and batch, not several per rank and chunk. A member sends two messages
// per chunk (its ask, its results) to its leader, and the leader one bundle per look at its
// mailbox to rank 0.

#include "group_master.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <vector>

#include <wq/chunk/wf.hpp>
#include <wq/loop_history.hpp>

namespace wq::detail {
namespace {

// The groups of a run's workers.
struct Groups {
    int size = 1;     // G
    int workers = 1;  // W

    [[nodiscard]] int group_of(int worker) const { return worker / size; }
    [[nodiscard]] int leader_of(int worker) const { return group_of(worker) * size; }
    // The number of workers in the group led by `leader`.
    [[nodiscard]] int members(int leader) const { return std::min(size, workers - leader); }
};

Groups groups_of(const WorkerContext& context) {
    return Groups{context.options().group_size, context.size()};
}

// Throws ProtocolError unless a timing from the wire is one the policies can take.
void check_timing(const ChunkTiming& timing, const char* what) {
    if (!std::isfinite(timing.busy_s) || timing.busy_s < 0.0 || !std::isfinite(timing.sum_sq_item_s))
        throw ProtocolError(std::string("master_worker: ") + what + " carries an invalid timing");
}

ChunkReport report_of(int worker, const ChunkTiming& timing) {
    return ChunkReport{worker, timing.items, timing.busy_s, std::max(0.0, timing.sum_sq_item_s)};
}

// The policy of a group's sub-master: the run's policy over the group's members; "wf" keeps the
// members' own weights.
std::unique_ptr<ChunkPolicy> group_policy(const ChunkPolicySpec& spec, int workers, int leader, int members) {
    const std::unique_ptr<ChunkPolicy> whole = spec.make(workers);
    if (const auto* wf = dynamic_cast<const chunk::WfPolicy*>(whole.get())) {
        const auto first = wf->weights().begin() + leader;
        return std::make_unique<chunk::WfPolicy>(std::vector<double>(first, first + members));
    }
    return spec.make(members);
}

// Rank 0's master: one batch per leader's ask.
class BatchMaster final : public CoordinatorRole {
public:
    void start(CoordinatorContext& context) override {
        _groups = Groups{context.options().group_size, context.size()};
        _policy = context.options().chunk.make(context.size());
        if (context.options().loop)
            _policy->attach(*context.options().loop);  // rank 0's policy learns for the whole loop
        _started.assign(static_cast<std::size_t>(_groups.group_of(context.size() - 1) + 1), false);
        _items = context.items();
    }

    [[nodiscard]] bool all_assigned() const override { return _policy && _next == _items; }

    void handle(CoordinatorContext& context, const Message& message) override {
        if (message.tag != tag_value(Tag::mw_batch_ask))
            unexpected_message("the master of groups", message);
        const int leader = message.source;
        if (leader < 0 || leader >= context.size() || _groups.leader_of(leader) != leader)
            throw ProtocolError("master_worker: worker " + std::to_string(leader) +
                                " asked for a batch but leads no group");
        const int members = _groups.members(leader);
        const auto group = static_cast<std::size_t>(_groups.group_of(leader));
        if (!_started.at(group)) {
            // The leader has begun: its members may ask it. Only a group led by rank 0 needs telling;
            // the others' members had their go through their leader.
            _started[group] = true;
            if (context.layout().rank_of(leader) == 0) {
                for (int worker = leader + 1; worker < leader + members; ++worker)
                    context.send_to_worker(worker, Tag::mw_group_start, {});
            }
        }
        for (const MemberTiming& member : BatchAsk::decode(message.payload).members) {
            if (member.worker < leader || member.worker >= leader + members || member.total.items == 0)
                throw ProtocolError("master_worker: leader " + std::to_string(leader) +
                                    " reported a worker outside its group");
            check_timing(member.total, "a batch ask");
            _policy->record(report_of(member.worker, member.total));
        }
        // The policy's next chunk for each member, as if each had asked.
        const std::size_t remaining = context.items() - _next;
        std::size_t count = 0;
        for (int worker = leader; worker < leader + members && count < remaining; ++worker) {
            const ChunkRequest request{context.items(), remaining - count, context.size(), worker};
            count += std::clamp<std::size_t>(_policy->next(request), 1, remaining - count);
        }
        const Range batch{_next, count};
        _next += count;
        context.send_to_worker(leader, Tag::mw_batch, ChunkGrant{batch}.encode());
        if (!batch.empty())
            context.trace(TraceKind::assign, batch, 0, context.layout().rank_of(leader));
    }

private:
    Groups _groups;
    std::unique_ptr<ChunkPolicy> _policy;
    std::size_t _next = 0;       // first item not yet handed out
    std::size_t _items = 0;
    std::vector<bool> _started;  // by group: its members were told to start
};

// A leader's sub-master: its group's batches, split into chunks for the members (numbered 0..G-1
// here, 0 the leader itself). `deliver` hands a member its chunk (empty: no more).
class GroupServer {
public:
    using Deliver = std::function<void(int member, Range chunk)>;

    GroupServer(WorkerContext& context, Groups groups, Deliver deliver)
        : _context(context),
          _leader(groups.leader_of(context.rank())),
          _members(groups.members(_leader)),
          _policy(group_policy(context.options().chunk, context.size(), _leader, _members)),
          _in_hand(static_cast<std::size_t>(_members)),
          _measured(static_cast<std::size_t>(_members)),
          _deliver(std::move(deliver)) {}

    void start() { ask_for_batch_if_due(); }

    // Member `member`'s request; after a chunk, with what it measured over it.
    void ask(int member, const GroupAsk& ask) {
        check_member(member, "asked");
        if (ask.after_chunk) {
            auto& in_hand = _in_hand[static_cast<std::size_t>(member)];
            if (in_hand.empty())
                throw ProtocolError("master_worker: worker " + std::to_string(_leader + member) +
                                    " finished a chunk it never got");
            in_hand.pop_front();
            if (ask.last.items > 0) {
                check_timing(ask.last, "a group ask");
                _policy->record(report_of(member, ask.last));
                ChunkTiming& total = _measured[static_cast<std::size_t>(member)];
                total.items += ask.last.items;
                total.busy_s += ask.last.busy_s;
                total.sum_sq_item_s += std::max(0.0, ask.last.sum_sq_item_s);
            }
        }
        _waiting.push_back(member);
        serve();
    }

    // Rank 0's answer to our batch ask.
    void on_batch(Range batch) {
        if (!_asking || batch.end() > _context.items())
            throw ProtocolError("master_worker: leader " + std::to_string(_leader) +
                                " got a batch it did not ask for");
        _asking = false;
        if (batch.empty()) {
            _no_more = true;
        } else {
            _pool.push_back(batch);
            _unassigned += batch.count;
            _received += batch.count;
            _last_batch = batch.count;
        }
        serve();
    }

    // Member `member` has every ask answered and will send nothing more.
    void leave(int member) {
        check_member(member, "left");
        if (member == 0 || _left[static_cast<std::size_t>(member)])
            throw ProtocolError("master_worker: worker " + std::to_string(_leader + member) + " left twice");
        _left[static_cast<std::size_t>(member)] = true;
        ++_left_count;
    }

    // True once every member but the leader has left.
    [[nodiscard]] bool members_left() const { return _left_count == _members - 1; }

private:
    void check_member(int member, const char* what) const {
        if (member < 0 || member >= _members)
            throw ProtocolError("master_worker: worker " + std::to_string(_leader + member) + " " + what +
                                " at leader " + std::to_string(_leader) + ", not its own");
    }

    // Answers the waiting requests while there are items, or with "no more" once rank 0 has none.
    void serve() {
        while (!_waiting.empty()) {
            const int member = _waiting.front();
            if (_unassigned == 0 && !_no_more)
                break;  // until our batch arrives
            _waiting.pop_front();
            if (_unassigned == 0) {
                _deliver(member, Range{});
                continue;
            }
            auto& in_hand = _in_hand[static_cast<std::size_t>(member)];
            const bool holds_a_sized_chunk = std::find(in_hand.begin(), in_hand.end(), true) != in_hand.end();
            std::size_t count = 1;
            if (!holds_a_sized_chunk) {
                const ChunkRequest request{_received, _unassigned, _members, member};
                count = std::clamp<std::size_t>(_policy->next(request), 1, _unassigned);
            }
            in_hand.push_back(!holds_a_sized_chunk);
            const Range chunk = take(count);
            _context.trace(TraceKind::assign, chunk, _context.layout().rank_of(_leader),
                           _context.layout().rank_of(_leader + member));
            _deliver(member, chunk);
        }
        ask_for_batch_if_due();
    }

    // Up to `count` items from the front of the pool (a chunk lies within one batch).
    Range take(std::size_t count) {
        Range& front = _pool.front();
        const Range chunk{front.first, std::min(count, front.count)};
        front = Range{front.first + chunk.count, front.count - chunk.count};
        if (front.empty())
            _pool.pop_front();
        _unassigned -= chunk.count;
        return chunk;
    }

    // The next batch is asked for when half of the last one is handed out: early enough that the
    // answer usually arrives before the group runs dry, late enough that a group does not hold two
    // large batches, which would leave the other groups idle at the end.
    void ask_for_batch_if_due() {
        if (_no_more || _asking || 2 * _unassigned > _last_batch)
            return;
        BatchAsk ask;
        for (int member = 0; member < _members; ++member) {
            ChunkTiming& total = _measured[static_cast<std::size_t>(member)];
            if (total.items > 0)
                ask.members.push_back(MemberTiming{_leader + member, total});
            total = ChunkTiming{};
        }
        _context.send_to_coordinator(Tag::mw_batch_ask, ask.encode());
        _context.trace(TraceKind::request, Range{}, _context.layout().rank_of(_leader), 0);
        _asking = true;
    }

    WorkerContext& _context;
    int _leader;
    int _members;
    std::unique_ptr<ChunkPolicy> _policy;
    std::deque<Range> _pool;      // items of our batches not yet handed out, in order
    std::size_t _unassigned = 0;  // items in the pool
    std::size_t _received = 0;    // items of every batch so far (the policy's N)
    std::size_t _last_batch = 0;
    bool _asking = false;  // a batch ask is in flight
    bool _no_more = false;
    std::deque<int> _waiting;                // members whose request waits for items
    std::vector<std::deque<bool>> _in_hand;  // by member: chunks not yet finished, true if sized
    std::vector<ChunkTiming> _measured;      // by member: since the last batch ask
    std::vector<bool> _left = std::vector<bool>(static_cast<std::size_t>(_members), false);
    int _left_count = 0;
    Deliver _deliver;
};

// What a worker of a group holds: its chunks, its requests in flight.
struct OwnChunks {
    std::deque<Range> chunks;     // handed to us, not yet computed
    std::size_t outstanding = 0;  // requests not yet answered
    bool no_more = false;

    void take(Range chunk) {
        --outstanding;
        if (chunk.empty())
            no_more = true;
        else
            chunks.push_back(chunk);
    }
};

// Clears the worker's between-items hook however the leader leaves (an abort unwinds through it,
// and a retry computed after that must not call into a leader that is gone).
struct BetweenItemsHook {
    WorkerContext& context;
    BetweenItemsHook(WorkerContext& c, std::function<void()> serve) : context(c) {
        context.set_between_items(std::move(serve));
    }
    BetweenItemsHook(const BetweenItemsHook&) = delete;
    BetweenItemsHook& operator=(const BetweenItemsHook&) = delete;
    ~BetweenItemsHook() { context.set_between_items({}); }
};

void lead(WorkerContext& context, Groups groups) {
    OwnChunks own;
    const int leader = context.rank();
    GroupServer server(context, groups, [&](int member, Range chunk) {
        if (member == 0) {
            own.take(chunk);
        } else {
            context.send_to_worker(leader + member, Tag::mw_group_chunk, ChunkGrant{chunk}.encode());
        }
    });
    const auto handle = [&](const Message& message) {
        switch (static_cast<Tag>(message.tag)) {
            case Tag::mw_group_ask:
                server.ask(message.source - leader, GroupAsk::decode(message.payload));
                return;
            case Tag::mw_group_leave:
                server.leave(message.source - leader);
                return;
            case Tag::mw_batch:
                server.on_batch(ChunkGrant::decode(message.payload).range);
                return;
            default:
                unexpected_message("a master_worker group leader", message);
        }
    };
    const auto ask_self = [&](const GroupAsk& ask) {
        ++own.outstanding;  // before the ask: the server may answer at once
        server.ask(0, ask);
    };
    const BetweenItemsHook hook(context, [&] {
        while (auto message = context.poll_strategy())
            handle(*message);
    });

    server.start();
    for (int k = 0; k <= context.options().prefetch; ++k)
        ask_self(GroupAsk{});
    for (;;) {
        while (auto message = context.poll())
            handle(*message);
        if (own.chunks.empty()) {
            if (own.outstanding == 0 && server.members_left())
                break;
            handle(context.wait());
            continue;
        }
        const Range chunk = own.chunks.front();
        own.chunks.pop_front();
        const ChunkTiming timing = context.compute(chunk);
        if (!own.no_more)
            ask_self(GroupAsk{true, timing});
    }
}

void follow(WorkerContext& context, int leader) {
    OwnChunks own;
    const auto ask = [&](const GroupAsk& request) {
        context.send_to_worker(leader, Tag::mw_group_ask, request.encode());
        ++own.outstanding;
        context.trace(TraceKind::request, Range{}, context.layout().rank_of(context.rank()),
                      context.layout().rank_of(leader));
    };
    const auto take = [&](const Message& message) {
        if (message.tag != tag_value(Tag::mw_group_chunk) || message.source != leader || own.outstanding == 0)
            unexpected_message("a master_worker group member", message);
        const Range chunk = ChunkGrant::decode(message.payload).range;
        if (chunk.end() > context.items())
            unexpected_message("a master_worker group member", message);
        own.take(chunk);
    };

    if (context.layout().rank_of(leader) == 0) {
        const Message start = context.wait();  // rank 0's first message to us
        if (start.tag != tag_value(Tag::mw_group_start))
            unexpected_message("a master_worker group member waiting for its start", start);
    }
    for (int k = 0; k <= context.options().prefetch; ++k)
        ask(GroupAsk{});
    for (;;) {
        while (auto message = context.poll())
            take(*message);
        if (own.chunks.empty()) {
            if (own.outstanding == 0)
                break;  // every ask answered, the last ones with "no more"
            take(context.wait());
            continue;
        }
        const Range chunk = own.chunks.front();
        own.chunks.pop_front();
        const ChunkTiming timing = context.compute(chunk);
        if (!own.no_more)
            ask(GroupAsk{true, timing});
    }
    context.send_to_worker(leader, Tag::mw_group_leave, {});
}

}  // namespace

std::unique_ptr<CoordinatorRole> make_batch_master() { return std::make_unique<BatchMaster>(); }

void work_in_group(WorkerContext& context) {
    if (context.items() == 0)
        return;  // every rank knows: nothing to ask for
    const Groups groups = groups_of(context);
    const int leader = groups.leader_of(context.rank());
    if (leader == context.rank())
        lead(context, groups);
    else
        follow(context, leader);
}

}  // namespace wq::detail
