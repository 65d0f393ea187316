// adaptive: the last fix the report proposes for its work queue (section 4.2.3): the master sends each
// slave a vector of rows, the slaves report their progress with non-blocking sends, and the master
// rebalances the vectors on the fly so that every slave needs the same time. It is the centralised
// scheme of M. J. Zaki, W. Li and S. Parthasarathy, "Customized dynamic load balancing for a network
// of workstations", Journal of Parallel and Distributed Computing 43(2), 1997: a central balancer measures
// each processor's rate at run time and moves work from the ranks predicted to finish last to those
// predicted to finish first. The rates are learned from run-time measurements as in adaptive factoring
// (R. L. Cariño and I. Banicescu, "Dynamic load balancing with adaptive factoring methods in scientific
// applications", The Journal of Supercomputing 44(1), 2008), but instead of sizing chunks handed out on
// request, the coordinator moves the unstarted tails of vectors the ranks already own.
//
// The protocol (the ad_ tags of messages.hpp):
//  - every rank starts on its static block (block_of) without a message: the coordinator knows the
//    blocks too, so the first item costs no round trip;
//  - a worker computes its vector from the front, one item at a time through context.compute(), and
//    looks at its mailbox between items. The results stream to rank 0 anyway, so they are the progress
//    report: the coordinator sees each one in on_result() and sends no extra message for it;
//  - the coordinator estimates each rank's seconds per item as an exponentially weighted average of
//    the intervals between its results on the coordinator's clock. A rank that has gone longer than
//    that without a result is at least that slow, so the silence counts too (a stalled rank is noticed
//    without its result);
//  - it predicts rank i's finish as remaining_i * seconds_per_item_i. When the latest predicted finish
//    is far enough above the earliest (see rebalance()), it sends `release k` to the latest rank, with
//    k what that rank holds beyond its share of the common finish time T = sum(remaining) / sum(rates)
//    (for two ranks: the k that makes both predictions equal);
//  - the asked rank cuts at most k items from the tail of its vector (items it has started are no
//    longer in it, so none of those can leave) and answers `released` with what it cut, maybe nothing;
//  - the coordinator pours the released items onto the ranks whose predicted finish is lowest
//    (water-filling, hand_out()) with `items` messages, appended to their vectors;
//  - a rank that runs dry needs no message to say so: its last result brings its remaining count to
//    zero, and the coordinator then asks for work on its behalf at once, ignoring the thresholds;
//  - when on_result() has counted all N items, the coordinator sends `stop` to every rank; a worker
//    loops until it gets it. N = 0 stops at start().
//
// Why no message is left over: a release request is always answered, even by a rank that has finished
// (it releases nothing), because a worker handles messages until `stop`, and `stop` is sent after the
// request (one sender, one mailbox: in order). The answer precedes the rank's `done`, which the engine
// waits for. Messages from a worker to the coordinator arrive in order too, so when a `released` answer
// arrives, every result the rank computed before answering has arrived: the coordinator's remaining
// count of that rank is then exact, which is why an empty answer cannot be followed by another futile
// request to the same rank.
//
// Thrashing is prevented three ways: at most one release request per rank is in flight; a move must
// gain more than a fifth of the latest predicted finish (and more than two of the slow rank's items and
// two move latencies); and a rank is asked to release at most once per eight of its item times (or four
// move latencies) since it last gave or got items. An idle rank overrides the last two: it takes
// whatever helps, at once.

#include "adaptive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>
#include <optional>
#include <string>

#include "static_share.hpp"

namespace wq::detail {

namespace {

// Weight of the newest interval in the per-item time average: about the last five items count.
constexpr double rate_weight = 0.2;
// A move must shorten the predicted run by more than this fraction of the latest finish; below it,
// the estimates' noise would move items back and forth.
constexpr double spread_fraction = 0.2;
// A rank is asked to release at most once per this many of its item times since it last gave or got
// items ...
constexpr double settle_items = 8.0;
// ... or this many move latencies (request sent to items released), whichever is longer.
constexpr double settle_latencies = 4.0;

double seconds(Clock::duration duration) { return std::chrono::duration<double>(duration).count(); }

// The exponentially weighted average after `sample`; an average of 0 means no sample yet.
double blend(double average, double sample) {
    return average > 0.0 ? rate_weight * sample + (1.0 - rate_weight) * average : sample;
}

// What the coordinator knows of one rank.
struct RankState {
    std::size_t owned = 0;                       // items given to the rank and not released by it
    std::size_t done = 0;                        // items whose results arrived
    std::size_t requested = 0;                   // k of the release request in flight; 0 if none
    bool releasing = false;                      // a release request is in flight
    double item_s = 0.0;                         // average seconds per item; 0 until the first result
    Clock::time_point rate_clock;                // the last result, or when work reached the idle rank
    std::optional<Clock::time_point> last_move;  // when the rank last gave or got items
    Clock::time_point request_sent;              // when the release request in flight was sent
    int given_up = 0;  // Options::reissue: release requests it did not answer in time, still due

    [[nodiscard]] std::size_t remaining() const { return owned - done; }
    // What it will hold once its release request is answered in full.
    [[nodiscard]] std::size_t planned() const { return remaining() - std::min(requested, remaining()); }
};

class Rebalancer final : public CoordinatorRole {
public:
    explicit Rebalancer(AdaptiveClock clock) : _clock(std::move(clock)) {}

    void start(CoordinatorContext& context) override {
        const auto now = _clock();
        _ranks.resize(static_cast<std::size_t>(context.size()));
        for (int r = 0; r < context.size(); ++r) {
            RankState& rank = _ranks[static_cast<std::size_t>(r)];
            rank.owned = block_of(context.items(), context.size(), r).count;
            rank.rate_clock = now;
        }
        _est_s.resize(_ranks.size());
        if (context.items() == 0)
            stop(context);
    }

    void on_result(CoordinatorContext& context, int source, Range range,
                   std::span<const std::byte> /*note*/) override {
        if (range.empty())
            return;
        RankState& rank = _ranks[static_cast<std::size_t>(source)];
        if (range.count > rank.remaining()) {
            throw ProtocolError("adaptive: worker " + std::to_string(source) +
                                " computed items it did not own");
        }
        // Learn the rate from the interval since the rank's previous result.
        const auto now = _clock();
        const double sample_s = seconds(now - rank.rate_clock) / static_cast<double>(range.count);
        rank.item_s = blend(rank.item_s, sample_s);
        rank.rate_clock = now;
        rank.done += range.count;
        _delivered += range.count;
        if (_delivered == context.items()) {
            stop(context);
            return;
        }
        rebalance(context, now);
    }

    void handle(CoordinatorContext& context, const Message& message) override {
        if (message.tag != tag_value(Tag::ad_released))
            unexpected_message("the adaptive coordinator", message);
        RankState& rank = _ranks[static_cast<std::size_t>(message.source)];
        const auto now = _clock();
        if (!rank.releasing && rank.given_up > 0) {
            // The late answer to a request given up on: what it released is handed out as usual.
            --rank.given_up;
            rank.requested = std::numeric_limits<std::size_t>::max();
        } else if (!rank.releasing) {
            throw ProtocolError("adaptive: worker " + std::to_string(message.source) +
                                " released items unasked");
        } else {
            _latency_s = blend(_latency_s, seconds(now - rank.request_sent));
        }

        const std::vector<Range> released = RangeList::decode(message.payload).ranges;
        std::size_t count = 0;
        for (const Range& range : released)
            count += range.count;
        if (count > rank.requested || count > rank.remaining() || (count > 0 && _stopped)) {
            throw ProtocolError("adaptive: worker " + std::to_string(message.source) +
                                " released more items than it was asked for or held");
        }
        rank.releasing = false;
        rank.requested = 0;
        rank.owned -= count;
        if (count > 0)
            hand_out(context, message.source, released, count, now);
        rebalance(context, now);
    }

private:
    // Options::reissue: a release request unanswered for three of the rank's item times (at least
    // WorkerContext::kLeastPatience, as a thief waits for a victim) is given up on, so that one
    // silent rank does not keep the others from being rebalanced: a live rank answers between its
    // items. Its items are then the engine's to copy once the others are idle (coordinator.cpp).
    void give_up_on_silent(Clock::time_point now) {
        for (RankState& rank : _ranks) {
            if (!rank.releasing)
                continue;
            const double patience_s = std::max(3.0 * rank.item_s, 0.020);
            if (seconds(now - rank.request_sent) <= patience_s)
                continue;
            rank.releasing = false;
            rank.requested = 0;
            ++rank.given_up;
        }
    }

    void stop(CoordinatorContext& context) {
        _stopped = true;
        for (int r = 0; r < context.size(); ++r)
            context.send_to_worker(r, Tag::ad_stop, {});
    }

    // Fills _est_s with each rank's seconds per item; false while no rank has reported a result.
    bool estimate(Clock::time_point now) {
        double known_s = 0.0;
        std::size_t known = 0;
        for (const RankState& rank : _ranks) {
            if (rank.item_s > 0.0) {
                known_s += rank.item_s;
                ++known;
            }
        }
        if (known == 0)
            return false;
        // A rank without a result yet is assumed average; one silent for longer than its average is
        // at least as slow as its silence.
        const double mean_s = known_s / static_cast<double>(known);
        for (std::size_t r = 0; r < _ranks.size(); ++r) {
            const RankState& rank = _ranks[r];
            double est_s = rank.item_s > 0.0 ? rank.item_s : mean_s;
            if (rank.remaining() > 0)
                est_s = std::max(est_s, seconds(now - rank.rate_clock));
            _est_s[r] = std::max(est_s, 1e-9);
        }
        return true;
    }

    // Asks the rank predicted to finish last to release items, if that is worth a message.
    void rebalance(CoordinatorContext& context, Clock::time_point now) {
        if (_stopped || _ranks.size() < 2 || !estimate(now))
            return;
        if (context.options().reissue)
            give_up_on_silent(now);
        double total_remaining = 0.0;
        double total_rate = 0.0;
        double min_finish_s = HUGE_VAL;
        std::size_t idle = 0;
        std::size_t releasing = 0;
        std::optional<std::size_t> source;
        double source_finish_s = -1.0;
        for (std::size_t r = 0; r < _ranks.size(); ++r) {
            const RankState& rank = _ranks[r];
            const double finish_s = static_cast<double>(rank.planned()) * _est_s[r];
            total_remaining += static_cast<double>(rank.remaining());
            total_rate += 1.0 / _est_s[r];
            min_finish_s = std::min(min_finish_s, finish_s);
            if (rank.remaining() == 0)
                ++idle;
            if (rank.releasing)
                ++releasing;
            // One item may be in progress; a source must hold at least one more. A rank that has
            // not answered an earlier request is not asked again.
            if (!rank.releasing && rank.given_up == 0 && rank.remaining() >= 2 &&
                finish_s > source_finish_s) {
                source = r;
                source_finish_s = finish_s;
            }
        }
        if (!source)
            return;
        RankState& rank = _ranks[*source];
        const double est_s = _est_s[*source];

        // Release what the source holds beyond its share of the common finish time.
        const double common_finish_s = total_remaining / total_rate;
        const double excess = static_cast<double>(rank.remaining()) - common_finish_s / est_s;
        double k = std::floor(std::min(excess, static_cast<double>(rank.remaining() - 1)) + 1e-9);

        // An idle rank not yet served by a request in flight takes whatever helps, even one item when
        // the estimates call it a draw (they count the item in progress as whole); otherwise the move
        // must be worth its messages and the source must have settled since its last move.
        const bool someone_waits = idle > releasing;
        const double unstarted_s = static_cast<double>(rank.remaining() - 1) * est_s;
        if (someone_waits && k < 1.0 && unstarted_s > _latency_s)
            k = 1.0;
        if (k < 1.0)
            return;
        if (!someone_waits) {
            const double threshold_s =
                std::max({spread_fraction * source_finish_s, 2.0 * est_s, 2.0 * _latency_s});
            if (source_finish_s - min_finish_s <= threshold_s)
                return;
            const double settle_s = std::max(settle_items * est_s, settle_latencies * _latency_s);
            if (rank.last_move && seconds(now - *rank.last_move) < settle_s)
                return;
        }
        rank.releasing = true;
        rank.requested = static_cast<std::size_t>(k);
        rank.request_sent = now;
        rank.last_move = now;
        context.send_to_worker(static_cast<int>(*source), Tag::ad_release,
                               ReleaseAsk{rank.requested}.encode());
    }

    // Pours `count` items released by rank `from` onto the ranks predicted to finish first, raising
    // their common predicted finish ("water level") until the items are used up.
    void hand_out(CoordinatorContext& context, int from, const std::vector<Range>& released,
                  std::size_t count, Clock::time_point now) {
        if (!estimate(now)) {
            throw ProtocolError("adaptive: items were released before any rate was known");
        }
        std::vector<std::size_t> order(_ranks.size());
        std::iota(order.begin(), order.end(), std::size_t{0});
        const auto finish_s = [&](std::size_t r) {
            return static_cast<double>(_ranks[r].planned()) * _est_s[r];
        };
        std::sort(order.begin(), order.end(),
                  [&](std::size_t a, std::size_t b) { return finish_s(a) < finish_s(b); });

        // The level: the lowest `filled` ranks rise to it, the next one's finish is above it.
        double planned = 0.0;
        double rate = 0.0;
        double level_s = 0.0;
        std::size_t filled = 0;
        while (filled < order.size()) {
            const std::size_t r = order[filled++];
            planned += static_cast<double>(_ranks[r].planned());
            rate += 1.0 / _est_s[r];
            level_s = (static_cast<double>(count) + planned) / rate;
            if (filled == order.size() || level_s <= finish_s(order[filled]))
                break;
        }
        std::vector<std::size_t> shares(filled, 0);
        std::size_t given = 0;
        for (std::size_t i = 0; i < filled; ++i) {
            const std::size_t r = order[i];
            const double share = std::floor(level_s / _est_s[r] - static_cast<double>(_ranks[r].planned()));
            shares[i] = std::min(static_cast<std::size_t>(std::max(share, 0.0)), count - given);
            given += shares[i];
        }
        // Rounding leaves fewer than `filled` items: one more each to the earliest finishers.
        for (std::size_t i = 0; given < count; i = (i + 1) % filled, ++given)
            ++shares[i];

        // Cut the released ranges, in order, into the shares.
        std::size_t next = 0;
        Range piece = released.empty() ? Range{} : released[0];
        for (std::size_t i = 0; i < filled; ++i) {
            if (shares[i] == 0)
                continue;
            std::vector<Range> ranges;
            for (std::size_t left = shares[i]; left > 0;) {
                while (piece.empty())
                    piece = released[++next];
                const std::size_t take = std::min(left, piece.count);
                ranges.push_back(Range{piece.first, take});
                piece = Range{piece.first + take, piece.count - take};
                left -= take;
            }
            RankState& rank = _ranks[order[i]];
            // An idle rank's rate clock starts when work reaches it, not at its last result.
            if (rank.remaining() == 0)
                rank.rate_clock = now;
            rank.owned += shares[i];
            rank.last_move = now;
            context.send_to_worker(static_cast<int>(order[i]), Tag::ad_items, RangeList{ranges}.encode());
            for (const Range& range : ranges) {
                context.trace(TraceKind::reassign, range, context.layout().rank_of(from),
                              context.layout().rank_of(static_cast<int>(order[i])));
            }
        }
    }

    AdaptiveClock _clock;
    std::vector<RankState> _ranks;
    std::vector<double> _est_s;  // seconds per item as estimate() last saw them
    std::size_t _delivered = 0;
    double _latency_s = 0.0;  // average time from a release request to its answer
    bool _stopped = false;
};

// Gives up at most `count` items from the tail of `vector`, in ascending order.
std::vector<Range> release_tail(std::deque<Range>& vector, std::size_t count) {
    std::vector<Range> released;
    while (count > 0 && !vector.empty()) {
        Range& last = vector.back();
        const std::size_t take = std::min(count, last.count);
        released.push_back(Range{last.end() - take, take});
        last.count -= take;
        count -= take;
        if (last.empty())
            vector.pop_back();
    }
    std::reverse(released.begin(), released.end());
    return released;
}

}  // namespace

std::unique_ptr<CoordinatorRole> Adaptive::coordinator_role() const {
    return make_rebalancer([] { return Clock::now(); });
}

std::unique_ptr<CoordinatorRole> make_rebalancer(AdaptiveClock clock) {
    return std::make_unique<Rebalancer>(std::move(clock));
}

void Adaptive::work(WorkerContext& context) {
    // This rank's vector: the items it owns and has not started, in the order it will compute them.
    std::deque<Range> vector;
    if (const Range block = block_of(context.items(), context.size(), context.rank()); !block.empty()) {
        vector.push_back(block);
    }
    bool stop = false;
    const auto take = [&](const Message& message) {
        switch (static_cast<Tag>(message.tag)) {
            case Tag::ad_items:
                for (const Range& range : RangeList::decode(message.payload).ranges) {
                    // Checked as master_worker checks its grants: the body must never see an item
                    // outside the run.
                    if (range.end() > context.items())
                        throw ProtocolError("adaptive: the coordinator sent items outside the run");
                    if (!range.empty())
                        vector.push_back(range);
                }
                break;
            case Tag::ad_release: {
                const auto count = ReleaseAsk::decode(message.payload).count;
                context.send_to_coordinator(Tag::ad_released,
                                            RangeList{release_tail(vector, count)}.encode());
                break;
            }
            case Tag::ad_stop:
                stop = true;
                break;
            default:
                unexpected_message("an adaptive worker", message);
        }
    };

    while (!stop) {
        // Answer release requests and take new items between items, never during one.
        while (!stop) {
            auto message = context.poll();
            if (!message)
                break;
            take(*message);
        }
        if (stop)
            break;
        if (vector.empty()) {
            take(context.wait());
            continue;
        }
        // Start the front item: from here on it is no longer in the vector, so it cannot be released.
        const std::size_t item = vector.front().first;
        vector.front() = Range{item + 1, vector.front().count - 1};
        if (vector.front().empty())
            vector.pop_front();
        context.compute(Range{item, 1});
    }
    if (!vector.empty() && !context.options().reissue)  // with copies, stop may follow theirs
        throw ProtocolError("adaptive: told to stop with items left");
}

}  // namespace wq::detail
