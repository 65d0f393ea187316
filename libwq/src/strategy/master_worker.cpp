// master_worker: self-scheduling (report section 4.2.3, "Warteschleife"). Workers ask rank 0's master
// for work; the master answers each request with the next chunk of items, sized by the chunk policy
// (wq/chunk_policy.hpp), until none are left.
//
// The report's weaknesses, and what is done about them here:
//  - a worker idled through every request's round trip: a worker keeps Options::prefetch requests in
//    flight while it computes, so the next chunk is usually there when the current one ends;
//  - the master took a whole process: it is a thread beside rank 0's worker and waits without
//    spinning (the transport probes with a growing sleep), so P ranks give P computing workers;
//  - every process held the whole image: results go to rank 0 chunk by chunk (the engine);
//  - one row per request was too fine a grain: the chunk policies hand out large chunks early and
//    small ones at the end.
//
// One message each way per chunk: a worker's request for its next chunk rides on the last result
// message of the chunk it has just computed (with that chunk's measurements, which the adaptive
// policies AWF-B, AWF-C and AF learn from), and the master answers with the next chunk or "no more".
// Only the first 1 + prefetch requests go out alone. A worker thus always has 1 + prefetch chunks
// asked for or in hand until the master says no more; it leaves when every request is answered.
//
// With Options::group_size > 1 the master is split in two levels (group_master.cpp): rank 0 hands
// batches to group leaders, which serve their groups' workers.

#include "master_worker.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <vector>

#include <wq/detail/clock.hpp>
#include <wq/loop_history.hpp>

#include "group_master.hpp"

namespace wq::detail {
namespace {

// The master. Prefetch is there to hide the round trip of a request, not to commit work: a worker
// holds at most one chunk sized by the policy, and its other requests in flight are answered with
// single items that keep it busy while its next chunk travels. Otherwise the 1 + prefetch chunks a
// worker holds would be taken out of the policy's batches ahead of need: rank 0's requests, which
// reach the master first, took two of FAC2's first chunks (a quarter of the work each at 2 ranks),
// and a slow rank sat on a second large chunk it could not start for a long time (measured at
// 256x192 with rank 1 three times slower: FAC2 finished at 1.63x the ideal, ss at 1.06x).
class Master final : public CoordinatorRole {
public:
    void start(CoordinatorContext& context) override {
        _policy = context.options().chunk.make(context.size());
        if (context.options().loop)
            _policy->attach(*context.options().loop);
        _in_hand.resize(static_cast<std::size_t>(context.size()));
        _items = context.items();
    }

    void handle(CoordinatorContext& context, const Message& message) override {
        if (message.tag != tag_value(Tag::mw_request))
            unexpected_message("the master", message);
        answer(context, message.source, ChunkAsk::decode(message.payload));
    }

    [[nodiscard]] bool all_assigned() const override { return _policy && _next == _items; }

    void on_result(CoordinatorContext& context, int source, Range /*range*/,
                   std::span<const std::byte> note) override {
        if (!note.empty())
            answer(context, source, ChunkAsk::decode(note));
    }

private:
    // Learns from the worker's last chunk, then hands it the next one, or "no more".
    void answer(CoordinatorContext& context, int worker, const ChunkAsk& ask) {
        auto& in_hand = _in_hand.at(static_cast<std::size_t>(worker));
        if (ask.last.items > 0) {
            // The worker computes its chunks in the order it got them: this one is the oldest.
            if (in_hand.empty())
                throw ProtocolError("master_worker: worker " + std::to_string(worker) +
                                    " finished a chunk it never got");
            const Grant oldest = in_hand.front();
            in_hand.pop_front();
            // The chunk's total time as seen from here, for AWF-D and AWF-E: compute plus overhead.
            const double elapsed_s = std::chrono::duration<double>(Clock::now() - oldest.granted).count();
            _policy->record(
                ChunkReport{worker, ask.last.items, ask.last.busy_s, ask.last.sum_sq_item_s, elapsed_s});
        }
        const std::size_t remaining = context.items() - _next;
        if (remaining == 0) {
            context.send_to_worker(worker, Tag::mw_chunk, ChunkGrant{Range{}}.encode());
            return;
        }
        const bool holds_a_sized_chunk =
            std::any_of(in_hand.begin(), in_hand.end(), [](const Grant& grant) { return grant.sized; });
        std::size_t count = 1;
        if (!holds_a_sized_chunk) {
            const ChunkRequest request{context.items(), remaining, context.size(), worker};
            count = std::clamp<std::size_t>(_policy->next(request), 1, remaining);
        }
        in_hand.push_back(Grant{!holds_a_sized_chunk, Clock::now()});
        const Range chunk{_next, count};
        context.send_to_worker(worker, Tag::mw_chunk, ChunkGrant{chunk}.encode());
        context.trace(TraceKind::assign, chunk, 0, context.layout().rank_of(worker));
        _next += count;
    }

    // A chunk handed out and not yet finished.
    struct Grant {
        bool sized = false;         // sized by the policy (else a single item answering a prefetch)
        Clock::time_point granted;  // when it was handed out
    };

    std::unique_ptr<ChunkPolicy> _policy;
    std::size_t _next = 0;  // first item not yet handed out
    std::size_t _items = 0;
    std::vector<std::deque<Grant>> _in_hand;  // by worker: its chunks not yet finished, oldest first
};

// Rank 0's part, as the options say: the single master, or the master of groups
// (Options::group_size, group_master.cpp).
class MasterOfEither final : public CoordinatorRole {
public:
    void start(CoordinatorContext& context) override {
        if (context.options().group_size > 1)
            _role = make_batch_master();
        else
            _role = std::make_unique<Master>();
        _role->start(context);
    }
    void handle(CoordinatorContext& context, const Message& message) override {
        _role->handle(context, message);
    }
    void on_result(CoordinatorContext& context, int source, Range range,
                   std::span<const std::byte> note) override {
        _role->on_result(context, source, range, note);
    }
    [[nodiscard]] bool all_assigned() const override { return _role && _role->all_assigned(); }

private:
    std::unique_ptr<CoordinatorRole> _role;
};

}  // namespace

std::unique_ptr<CoordinatorRole> MasterWorker::coordinator_role() const {
    return std::make_unique<MasterOfEither>();
}

void MasterWorker::work(WorkerContext& context) {
    if (context.options().group_size > 1) {
        work_in_group(context);
        return;
    }
    if (context.items() == 0)
        return;                   // every rank knows: nothing to ask for
    std::deque<Range> chunks;     // handed to us, not yet computed
    std::size_t outstanding = 0;  // requests not yet answered
    bool no_more = false;

    const auto take = [&](const Message& message) {
        if (message.tag != tag_value(Tag::mw_chunk))
            unexpected_message("a master_worker worker", message);
        const Range chunk = ChunkGrant::decode(message.payload).range;
        if (outstanding == 0 || chunk.end() > context.items())
            unexpected_message("a master_worker worker", message);
        --outstanding;
        if (chunk.empty())
            no_more = true;
        else
            chunks.push_back(chunk);
    };
    const auto asked = [&] {
        ++outstanding;
        context.trace(TraceKind::request, Range{}, context.layout().rank_of(context.rank()), 0);
    };
    const WorkerContext::NoteFn next_request = [](const ChunkTiming& timing) {
        return ChunkAsk{timing}.encode();
    };

    const auto alone = static_cast<std::size_t>(context.options().prefetch) + 1;
    for (std::size_t k = 0; k < alone; ++k) {
        context.send_to_coordinator(Tag::mw_request, ChunkAsk{}.encode());
        asked();
    }
    for (;;) {
        while (auto message = context.poll())
            take(*message);
        if (chunks.empty()) {
            if (outstanding == 0)
                break;  // every request answered, the last ones with "no more"
            take(context.wait());
            continue;
        }
        const Range chunk = chunks.front();
        chunks.pop_front();
        if (no_more) {
            (void)context.compute(chunk);
        } else {
            (void)context.compute(chunk, next_request);
            asked();
        }
    }
}

}  // namespace wq::detail
