#pragma once
/// @file
/// Results kept where they are computed: wq::reduce() folds them into one value per block of items on
/// the rank that computed the block, so only the blocks' values travel to rank 0; wq::map_local()
/// hands each result to a sink on the rank that computed it, so none travels. Both are built on
/// wq/run.hpp and work unchanged with every strategy, chunk policy and coordinator mode.
/// @code
// clang-format off
///   // A sum whose bits do not depend on the strategy, the ranks or the chunks:
///   std::optional<double> sum = wq::reduce(transport, n, [](std::size_t i) { return term(i); },
///                                          0.0, std::plus<>{}, options);
///   if (sum)                                      // rank 0 only
///       std::printf("%.17g\n", *sum);
///   // Each rank writes its own results (a file per rank, say); rank 0 gets only the report:
///   wq::RunReport report = wq::map_local(transport, n, body,
///       [&](std::size_t i, Row&& row) { file.write(i, row); }, options);
// clang-format on
/// @endcode

#include <algorithm>
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <wq/error.hpp>
#include <wq/options.hpp>
#include <wq/range.hpp>
#include <wq/run.hpp>
#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq {

/// How many consecutive items wq::reduce() folds into one value on the rank that computes them.
/// Larger blocks send fewer values to rank 0 but give the strategy coarser pieces to balance.
struct BlockItems {
    /// Items per block (the last block may hold fewer); >= 1. It decides how the results are
    /// grouped, so it is part of the answer: every rank must pass the same, and wq::reduce() checks.
    std::size_t count = 1024;
};

namespace detail {

/// One block's value: `identity`, then combined with each item's result in item order. A range
/// body is called once for the whole block.
template <class T, class Body, class Combine>
T fold_block(Body& body, Range block, const T& identity, Combine& combine) {
    T value = identity;
    if constexpr (RangeBody<Body>) {
        auto results = body(block);
        check_result_count(results.size(), block.count);
        for (auto& result : results)
            value = combine(std::move(value), std::move(result));
    } else {
        for (std::size_t item = block.first; item < block.end(); ++item)
            value = combine(std::move(value), body(item));
    }
    return value;
}

/// Rank 0's fold of the blocks' values in block order, from identity, as they arrive in any order:
/// a block that arrives early waits until every block before it has been folded in.
template <class T, class Combine>
class BlockFold {
public:
    BlockFold(T identity, Combine& combine) : _value(std::move(identity)), _combine(combine) {}

    /// Takes block `block`'s value; each block exactly once.
    void add(std::size_t block, T&& value) {
        if (block != _next) {
            _early.emplace(block, std::move(value));
            return;
        }
        fold(std::move(value));
        for (auto it = _early.begin(); it != _early.end() && it->first == _next; it = _early.erase(it))
            fold(std::move(it->second));
    }

    /// The fold of all `blocks` blocks.
    [[nodiscard]] T take(std::size_t blocks) && {
        if (_next != blocks || !_early.empty())
            throw ProtocolError("wq::reduce: rank 0 got " + std::to_string(_next + _early.size()) +
                                " block values in order for " + std::to_string(blocks) + " blocks");
        return std::move(_value);
    }

private:
    void fold(T&& value) {
        _value = _combine(std::move(_value), std::move(value));
        ++_next;
    }

    T _value;
    Combine& _combine;
    std::size_t _next = 0;            // the next block to fold in
    std::map<std::size_t, T> _early;  // blocks that arrived before _next
};

/// The options of the run over the blocks: the caller's, with the item count and block size in the
/// fingerprint. Both decide the answer's bits but not the run's size (the blocks), which is all the
/// handshake compares otherwise; the fingerprint is compared on every rank before any work starts,
/// and as a string it leaves the messages of other runs as they were.
inline Options options_for_blocks(const Options& options, std::size_t items, std::size_t block_items) {
    Options blocks = options;
    const std::string mine =
        "wq::reduce of " + std::to_string(items) + " items in blocks of " + std::to_string(block_items);
    blocks.fingerprint = options.fingerprint.empty() ? mine : options.fingerprint + "; " + mine;
    if (options.on_progress) {  // the caller's callable itself, not a copy of it
        blocks.on_progress = [&options](std::size_t done, std::size_t total) {
            options.on_progress(done, total);
        };
    }
    // Blocks of no items are refused through the handshake, as every rank hears of a problem there:
    // a rank that threw before it would leave the others waiting for it.
    if (block_items == 0)
        blocks.max_message_bytes = 0;
    return blocks;
}

/// The text of a configuration error of the run over the blocks, said in terms of the caller's items.
inline std::string reduce_config_problem(std::size_t items, std::size_t block_items,
                                         const ConfigError& error) {
    if (block_items == 0)
        return "wq::reduce needs blocks of at least 1 item, not 0";
    return "wq::reduce of " + std::to_string(items) + " items in blocks of " + std::to_string(block_items) +
           " (the run's items are the blocks): " + error.what();
}

}  // namespace detail

/// Folds the results of `body` over items 0..items-1 into one value, the same bits whatever the
/// strategy, chunk policy, coordinator mode or number of ranks: the items are grouped in blocks of
/// `block.count` consecutive items; the rank that computes a block folds it, in item order, as
/// `value = identity; value = combine(value, body(i))`; rank 0 then folds the blocks' values in
/// block order, `result = identity; result = combine(result, block_value)`. Only the blocks' values
/// travel to rank 0 (RankStats::result_bytes is `sizeof(T)` per block for a trivially copyable T),
/// and rank 0 holds only the values that arrive ahead of an earlier block.
///
/// The grouping is fixed, so the result is deterministic for any `combine`; it equals the plain left
/// fold over the items if `combine` is associative (floating-point `+` is only nearly so, hence the
/// fixed grouping); commutativity is not needed. `body` is an item body (`R body(std::size_t)`) or a
/// range body (`std::vector<R> body(wq::Range)`, called once per block). `combine(T, R)` and
/// `combine(T, T)` must return T, the type of `identity` (so an identity of `0` for a sum of doubles
/// does not compile: pass `0.0`). T is what results may be (wq::map_to()): default-constructible,
/// trivially copyable or Boost-serialisable. `combine` is called on the calling thread and, on rank
/// 0, also on the coordinator's thread, at the same time: it must not modify shared state.
///
/// Collective, like map_to(), with the same options on every rank, and the same `items`, `block` and
/// `identity`. The run schedules blocks, not items: the statistics, events and costs of `report`, the
/// on_progress counts and static_block's Options::grain count blocks, and an inline coordinator
/// answers other ranks between blocks (make blocks smaller if items are slow). Returns the result on rank 0
/// (`identity` for no items) and std::nullopt elsewhere; `report`, if given, receives the run's statistics.
/// Throws wq::ConfigError on every rank if the options, the item count or the block size differ between
/// ranks, or the block size is 0; a body's exception ends the run on every rank as with map_to().
template <class Body, class T, class Combine>
requires(ItemBody<Body> ||
         RangeBody<Body>) std::optional<T> reduce(Transport& transport, std::size_t items, BlockItems block,
                                                  Body&& body, T identity, Combine&& combine,
                                                  const Options& options = {}, RunReport* report = nullptr) {
    using R = result_of_t<Body>;
    static_assert(std::is_same_v<std::remove_cvref_t<std::invoke_result_t<Combine&, T, R>>, T> &&
                      std::is_same_v<std::remove_cvref_t<std::invoke_result_t<Combine&, T, T>>, T>,
                  "wq::reduce: combine(T, R) and combine(T, T) must return T, the identity's type "
                  "(for a sum of doubles pass 0.0 as the identity, not 0)");
    static_assert(std::is_default_constructible_v<T>, "wq::reduce: T must be default-constructible");
    using Fold = detail::BlockFold<T, std::remove_reference_t<Combine>>;

    const std::size_t size = block.count;
    const std::size_t blocks = size == 0 ? 0 : items / size + (items % size != 0 ? 1 : 0);
    const Options block_options = detail::options_for_blocks(options, items, size);
    std::optional<Fold> fold;  // rank 0's
    if (transport.rank() == 0)
        fold.emplace(identity, combine);
    RunReport run;
    try {
        run = wq::map_to(
            transport, blocks,
            [&](std::size_t b) -> T {
                const std::size_t first = b * size;
                return detail::fold_block(body, Range{first, std::min(size, items - first)}, identity,
                                          combine);
            },
            [&](std::size_t b, T&& value) { fold->add(b, std::move(value)); }, block_options);
    } catch (const ConfigError& e) {
        throw ConfigError(detail::reduce_config_problem(items, size, e));
    }
    if (report)
        *report = std::move(run);
    if (!fold)
        return std::nullopt;
    return std::move(*fold).take(blocks);
}

/// reduce() in blocks of BlockItems{}.count (1024) items.
template <class Body, class T, class Combine>
requires(ItemBody<Body> ||
         RangeBody<Body>) std::optional<T> reduce(Transport& transport, std::size_t items, Body&& body,
                                                  T identity, Combine&& combine, const Options& options = {},
                                                  RunReport* report = nullptr) {
    return wq::reduce(transport, items, BlockItems{}, std::forward<Body>(body), std::move(identity),
                      std::forward<Combine>(combine), options, report);
}

/// Computes `body` for every item 0..items-1 like map_to(), but hands each result to
/// `local_sink(item, R&&)` on the rank that computed it instead of sending it to rank 0: no result
/// byte travels (RankStats::result_bytes is 0), and rank 0 holds none of the other ranks' results.
/// Each item reaches exactly one rank's sink, once, right after the body computed it (after the range
/// body's call that returned it): in item order within each chunk, chunk after chunk. Like for_each(),
/// it never re-issues work (Options::reissue is taken as off): a copy would reach a second sink.
///
/// Threading: on each rank the sink runs on the thread that called map_local(), one call at a time,
/// never while that rank's body runs, and never on rank 0's coordinator thread. With the in-process
/// transport the ranks are threads of one process, so the sinks of different ranks do run at the same
/// time. With CoordinatorMode::dedicated rank 0 computes nothing and its sink is never called.
///
/// The sink's time counts as the body's (RankStats::busy_s, the adaptive policies' measurements). If
/// a body or a sink throws, the run ends as with map_to(); the sinks have then seen some items only.
/// Collective, with the same guarantees and errors as map_to(). Returns the run's statistics
/// (complete on rank 0; Options::trace's chunk events tell which rank computed which items).
template <class Body, class LocalSink>
requires(ItemBody<Body> || RangeBody<Body>) RunReport
    map_local(Transport& transport, std::size_t items, Body&& body, LocalSink&& local_sink,
              const Options& options = {}) {
    using R = result_of_t<Body>;
    static_assert(!std::is_void_v<R>, "map_local needs a body that returns a result; use for_each otherwise");
    static_assert(std::is_invocable_v<LocalSink&, std::size_t, R&&>,
                  "map_local: the sink must be callable as local_sink(std::size_t item, R&& result)");
    if constexpr (RangeBody<Body>) {
        return wq::for_each(
            transport, items,
            [&](Range range) {
                auto results = body(range);
                detail::check_result_count(results.size(), range.count);
                for (std::size_t k = 0; k < range.count; ++k)
                    local_sink(range.first + k, std::move(results[k]));
            },
            options);
    } else {
        return wq::for_each(
            transport, items, [&](std::size_t item) { local_sink(item, body(item)); }, options);
    }
}

}  // namespace wq
