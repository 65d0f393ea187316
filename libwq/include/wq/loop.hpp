#pragma once
/// @file
/// The distributed loop turned inside out: instead of handing libwq a body to call (wq::map), the
/// caller asks for ranges and computes them in its own loop, as DLS4LB's DLS_StartChunk /
/// DLS_EndChunk do. For loops that cannot become a callback: the program's main loop, a body that
/// uses module variables or calls MPI itself between chunks.
/// @code
// clang-format off
///   wq::Loop loop;
///   loop.begin(transport, items, options);       // collective, like wq::map
///   while (auto range = loop.next()) {
///       for (std::size_t i = range->first; i < range->end(); ++i)
///           compute(i);
///       loop.done(*range);                       // or done(*range, results) for rank 0's sink
///   }
///   wq::RunReport report = loop.finish();
// clang-format on
/// @endcode

#include <cstddef>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>

#include <wq/options.hpp>
#include <wq/range.hpp>
#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq {

/// Rank 0's receiver of a loop's results: the results of `range`, `range.count` items of the loop's
/// item_bytes each, in item order. Called on rank 0 where its coordinator runs (the calling thread
/// inside next() and done(), or libwq's coordinator thread), one call at a time, each item exactly
/// once (also with retries, re-issued ranges and resume, whose journal replays its items here first).
using LoopSink = std::function<void(Range range, std::span<const std::byte> results)>;

/// A distributed loop in pull style: begin(), then next() and done() for every range this rank is
/// given, then finish(). Every strategy, chunk policy, group size, retry, journal and resume of
/// wq::Options works as with wq::map, with the same guarantees: every item is computed by some rank
/// and reaches rank 0's sink exactly once, and what rank 0 receives does not depend on the strategy,
/// the ranks or their timing.
///
/// How it works (docs/DESIGN.md, "The loop interface"): libwq's engine runs on a stackful coroutine
/// (a Boost.Context fiber) on the calling thread. Where wq::map's engine would call the body, the
/// fiber switches back to the caller, whose next() returns the range; done() switches to the fiber
/// again, which sends the results and serves rank 0's coordinator. So every MPI call libwq makes
/// comes from the caller's thread, inside begin(), next(), done() and finish(): any MPI threading
/// level works, and the caller may make MPI calls of its own between them. With
/// CoordinatorMode::thread (the default where MPI_THREAD_MULTIPLE is given) rank 0's coordinator
/// also has a thread of its own; below MULTIPLE it runs inline, is served only inside next() and
/// done(), and rank 0 is then given one item per next() so that other ranks wait at most one item.
///
/// A range may be given out again: after fail() (with Options::retries), and, in a loop with
/// results and Options::reissue, a range that another rank holds too long; rank 0 keeps the first
/// copy. So the computation of a range must not have effects beyond its results (files, counters)
/// unless Options::reissue is off and retries are 0. A loop without results never re-issues (as
/// wq::for_each): what its ranks keep would hold a copied item twice.
///
/// One Loop runs one loop at a time on one thread; it may be begun again after finish(). Destroying
/// a Loop that has not finished (an exception in the caller's loop) fails every range it is given
/// from then on, so the run ends with an error on every rank rather than hang the others.
class Loop {
public:
    Loop();
    ~Loop();
    Loop(const Loop&) = delete;
    Loop& operator=(const Loop&) = delete;

    /// Starts a loop over items 0..items-1 without results (the caller keeps what it computes);
    /// Options::reissue is taken as off, so each item is given to one rank (unless it fails).
    /// Collective: every rank calls it with the same items and options. Throws wq::ConfigError on
    /// every rank if the options are invalid or differ between ranks, wq::Error if a loop is active.
    void begin(Transport& transport, std::size_t items, const Options& options = {});
    /// Starts a loop whose ranges' results, `item_bytes` bytes per item (>= 1), go to `sink` on rank
    /// 0 (other ranks may pass an empty sink). A resume journal records these bytes.
    void begin(Transport& transport, std::size_t items, std::size_t item_bytes, LoopSink sink,
               const Options& options = {});
    /// Starts a loop over items 0..results.size()-1 whose results land in `results` on rank 0, each
    /// in its slot; other ranks pass the same item count with an empty span to `items`.
    template <class R>
    requires std::is_trivially_copyable_v<R>
    void begin_into(Transport& transport, std::size_t items, std::span<R> results,
                    const Options& options = {}) {
        if (transport.rank() == 0 && results.size() != items)
            throw_results_size(results.size(), items);
        begin(
            transport, items, sizeof(R),
            [results](Range range, std::span<const std::byte> bytes) {
                std::memcpy(static_cast<void*>(results.data() + range.first), bytes.data(), bytes.size());
            },
            options);
    }

    /// The next range for this rank to compute, or nothing once this rank's share of the loop is
    /// over (every rank then calls finish()). Waits, without spinning, for work to arrive. Throws
    /// the run's error (wq::RemoteError on rank 0, wq::AbortedError elsewhere, as wq::map does) if
    /// the run failed; wq::Error if done() was not called for the previous range.
    [[nodiscard]] std::optional<Range> next();
    /// Reports `range` (the one next() returned) computed, without results (a loop begun without).
    void done(Range range);
    /// Reports `range` computed with its results: range.count * item_bytes bytes, in item order.
    void done(Range range, std::span<const std::byte> results);
    /// The same for typed results (sizeof(R) must be the loop's item_bytes).
    template <class R>
    requires std::is_trivially_copyable_v<R>
    void done(Range range, std::span<const R> results) { done(range, std::as_bytes(results)); }
    /// Reports that `range` could not be computed, saying why: like a body that throws, the range
    /// is given to another rank if Options::retries allows, else the run ends with `what` as its
    /// error on every rank.
    void fail(Range range, std::string_view what);

    /// Ends the loop (collective) and returns its statistics, complete on rank 0 (as wq::map's).
    /// Call it once next() has returned nothing. Throws the run's error if it failed.
    RunReport finish();

    /// True between begin() and the end of finish().
    [[nodiscard]] bool active() const noexcept;
    /// The results' bytes per item (0: a loop without results).
    [[nodiscard]] std::size_t item_bytes() const noexcept;

private:
    [[noreturn]] static void throw_results_size(std::size_t given, std::size_t items);
    struct State;
    std::unique_ptr<State> _state;
};

}  // namespace wq
