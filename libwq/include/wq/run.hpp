#pragma once
/// @file
/// The distributed loop: wq::map(), wq::map_to() and wq::for_each(). See wq/wq.hpp for an example.

#include <algorithm>
#include <chrono>
#include <concepts>
#include <cstddef>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <wq/detail/auto_run.hpp>
#include <wq/detail/clock.hpp>
#include <wq/detail/codec.hpp>
#include <wq/detail/engine.hpp>
#include <wq/error.hpp>
#include <wq/options.hpp>
#include <wq/range.hpp>
#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq {

/// A body that computes one item: `R body(std::size_t item)` (R may be void for for_each()).
template <class Body>
concept ItemBody = std::invocable<Body&, std::size_t> && !std::invocable<Body&, Range>;

/// A body that computes a contiguous range at once: `std::vector<R> body(wq::Range range)`, returning
/// range.count results in item order (for for_each(), any return type, ignored). Use it when a range
/// is cheaper than its items one by one, or to share a range among OpenMP threads.
template <class Body>
concept RangeBody = std::invocable<Body&, Range>;

namespace detail {

template <class Body>
struct body_result;
template <ItemBody Body>
struct body_result<Body> {
    using type = std::invoke_result_t<Body&, std::size_t>;
};
template <RangeBody Body>
struct body_result<Body> {
    using type = typename std::invoke_result_t<Body&, Range>::value_type;
};

/// Calls `call(item)` for each item of `range` on its own, timing each call into `timing`
/// (and into timing.item_s if set), until the sink asks to stop between two items
/// (Options::reissue: the rest was delivered from another copy). Returns the first item not called.
template <class Call>
std::size_t for_each_item_timed(Range range, RangeTiming& timing, Call&& call, PieceSink& sink) {
    for (std::size_t item = range.first; item < range.end(); ++item) {
        const auto start = Clock::now();  // simulated time under wq::sim
        call(item);
        const double item_s = seconds_since(start);
        timing.sum_sq_item_s += item_s * item_s;
        if (timing.item_s)
            timing.item_s->push_back(item_s);
        if (item + 1 < range.end() && sink.stop_requested())
            return item + 1;
    }
    return range.end();
}

/// Checks that a range body returned one result per item.
inline void check_result_count(std::size_t results, std::size_t items) {
    if (results != items) {
        throw Error("the range body returned " + std::to_string(results) + " results for " +
                    std::to_string(items) + " items");
    }
}

/// Runs `body` over `range` and hands the encoded results to `sink` in pieces of at most
/// sink.max_bytes() (or one item, if that is larger). Item bodies are timed one by one for the
/// adaptive chunk policies; so are range bodies, called per item, when the costs are recorded.
/// Otherwise a range body is called on sub-ranges sized to fit a piece, from `bytes_per_item`, the
/// estimate that this function keeps up to date across calls (0: unknown yet, so one item first).
template <class Body, class R>
void compute_pieces_unguarded(Body& body, Range range, RangeTiming& timing, PieceSink& sink,
                              double& bytes_per_item, ResultEncoder<R>& encoder, std::size_t& first);

template <class Body>
void compute_pieces(Body& body, Range range, RangeTiming& timing, PieceSink& sink, double& bytes_per_item) {
    using R = typename body_result<Body>::type;
    ResultEncoder<R> encoder;
    std::size_t first = range.first;  // the first item not yet handed to the sink
    try {
        compute_pieces_unguarded(body, range, timing, sink, bytes_per_item, encoder, first);
    } catch (const BodyFailure& failure) {
        // The results computed before the failure are kept: only the items from it on are lost.
        if (failure.item > first && encoder.count() == failure.item - first)
            sink.piece(Range{first, failure.item - first}, encoder.take(), false);
        throw;
    }
}

/// compute_pieces() without its handling of a failing body.
template <class Body, class R>
void compute_pieces_unguarded(Body& body, Range range, RangeTiming& timing, PieceSink& sink,
                              double& bytes_per_item, ResultEncoder<R>& encoder, std::size_t& first) {
    std::size_t end = range.end();  // where the items stop: the range's end, unless the sink said stop
    const auto flush_if_full = [&](std::size_t next) {
        if (encoder.bytes() >= sink.max_bytes()) {
            const std::size_t full = encoder.bytes();
            sink.piece(Range{first, next - first}, encoder.take(), next == range.end());
            first = next;
            encoder.reserve(full + 256);  // the next piece is likely as large
        }
    };
    if constexpr (RangeBody<Body>) {
        if (!timing.item_s) {
            timing.sum_sq_item_s = -1.0;
            if constexpr (encoding_of<R> == Encoding::raw)
                bytes_per_item = sizeof(R);
            while (first < range.end()) {
                std::size_t count = std::min(range.end() - first, sink.max_items_per_call());
                const double fit =
                    bytes_per_item > 0.0 ? static_cast<double>(sink.max_bytes()) / bytes_per_item : 1.0;
                if (fit < static_cast<double>(count))
                    count = std::max<std::size_t>(1, static_cast<std::size_t>(fit));
                if (bytes_per_item > 0.0)  // room for the piece and the message's trailer, up front
                    encoder.reserve(static_cast<std::size_t>(bytes_per_item * static_cast<double>(count)) +
                                    256);
                {  // the results are gone before the piece is sent: a worker holds one copy at a time
                    const std::vector<R> results = call_body(first, [&] {
                        return body(Range{first, count});
                    });
                    check_result_count(results.size(), count);
                    for (const R& result : results)
                        encoder.add(result);
                }
                bytes_per_item = static_cast<double>(encoder.bytes()) / static_cast<double>(count);
                sink.piece(Range{first, count}, encoder.take(), first + count == range.end());
                first += count;
                sink.between_items();
                if (first < range.end() && sink.stop_requested())
                    return;
            }
            return;
        }
        end = for_each_item_timed(
            range, timing,
            [&](std::size_t item) {
                const std::vector<R> one = call_body(item, [&] { return body(Range{item, 1}); });
                check_result_count(one.size(), 1);
                encoder.add(one.front());
                flush_if_full(item + 1);
                sink.between_items();
            },
            sink);
    } else {
        end = for_each_item_timed(
            range, timing,
            [&](std::size_t item) {
                encoder.add(call_body(item, [&] { return body(item); }));
                flush_if_full(item + 1);
                sink.between_items();
            },
            sink);
    }
    if (first < end)
        sink.piece(Range{first, end - first}, encoder.take(), true);
}

/// Runs a body without results over `range` and hands the sink one empty piece for it (and, if the
/// body fails, one for the items before the failure, which are done).
template <class Body>
void compute_without_results(Body& body, Range range, RangeTiming& timing, PieceSink& sink) {
    std::size_t end = range.end();  // where the items stop: the range's end, unless the sink said stop
    try {
        if constexpr (RangeBody<Body>) {
            if (!timing.item_s) {
                timing.sum_sq_item_s = -1.0;
                for (std::size_t first = range.first; first < range.end();) {
                    const std::size_t count = std::min(range.end() - first, sink.max_items_per_call());
                    call_body(first, [&] { (void)body(Range{first, count}); });
                    first += count;
                    sink.between_items();
                    if (first < range.end() && sink.stop_requested()) {
                        end = first;
                        break;
                    }
                }
            } else {
                end = for_each_item_timed(
                    range, timing,
                    [&](std::size_t item) {
                        call_body(item, [&] { (void)body(Range{item, 1}); });
                        sink.between_items();
                    },
                    sink);
            }
        } else {
            end = for_each_item_timed(
                range, timing,
                [&](std::size_t item) {
                    call_body(item, [&] { (void)body(item); });
                    sink.between_items();
                },
                sink);
        }
    } catch (const BodyFailure& failure) {
        if (failure.item > range.first)
            sink.piece(Range{range.first, failure.item - range.first}, Bytes{}, false);
        throw;
    }
    sink.piece(Range{range.first, end - range.first}, Bytes{}, true);
}

}  // namespace detail

/// The result type of a body: what an item body returns, or the element type of a range body's vector.
template <class Body>
using result_of_t = typename detail::body_result<Body>::type;

/// Computes `body` for every item 0..items-1, spread over the ranks of `transport` by the strategy
/// of `options`, and hands each result to `sink(item, R&&)` on rank 0 as its piece arrives (in no
/// particular order; each item exactly once). Collective: call it on every rank with the same items
/// and options. On rank 0, `sink` runs where the coordinator runs (Options::coordinator): on a libwq
/// thread while rank 0's own body calls run on the calling thread, or on the calling thread between
/// items; one call at a time either way. Results may be any type Boost.Serialization handles;
/// trivially copyable types and vectors of them are copied as raw bytes. A chunk's results travel in
/// pieces of at most Options::max_message_bytes, so no rank holds a whole chunk's results.
///
/// Returns the run's statistics (complete on rank 0). Throws wq::ConfigError on every rank if the
/// options are invalid or differ between ranks; if a body throws on any rank, the run ends on all
/// ranks, rank 0 throws wq::RemoteError with the message and the others throw wq::AbortedError.
template <class Body, class Sink>
requires(ItemBody<Body> || RangeBody<Body>) RunReport
    map_to(Transport& transport, std::size_t items, Body&& body, Sink&& sink, const Options& options = {}) {
    using R = result_of_t<Body>;
    static_assert(!std::is_void_v<R>, "map_to needs a body that returns a result; use for_each otherwise");
    double bytes_per_item = 0.0;  // learned from the pieces so far, to size a range body's calls
    const detail::ComputeFn compute = [&](Range range, detail::RangeTiming& timing,
                                          detail::PieceSink& pieces) {
        detail::compute_pieces(body, range, timing, pieces, bytes_per_item);
    };
    const detail::DeliverFn deliver = [&](Range range, std::span<const std::byte> bytes) {
        detail::decode_results<R>(
            bytes, range.count, [&](std::size_t k, R&& result) { sink(range.first + k, std::move(result)); });
    };
    return detail::run_resolving_auto(transport, items, compute, deliver, options,
                                      detail::result_encoding_of<R>());
}

/// Like map_to(), but collects the results: rank 0 gets all `items` results in index order, the other
/// ranks an empty vector. R must be default-constructible. `report`, if given, receives the statistics.
template <class Body>
requires(ItemBody<Body> || RangeBody<Body>) std::vector<result_of_t<Body>> map(Transport& transport,
                                                                               std::size_t items, Body&& body,
                                                                               const Options& options = {},
                                                                               RunReport* report = nullptr) {
    using R = result_of_t<Body>;
    std::vector<R> results(transport.rank() == 0 ? items : 0);
    RunReport run = map_to(
        transport, items, std::forward<Body>(body),
        [&](std::size_t item, R&& value) { results[item] = std::move(value); }, options);
    if (report)
        *report = std::move(run);
    return results;
}

/// Runs `body` for every item without collecting results (a body's return value is ignored).
/// Collective, with the same guarantees and errors as map_to(), except that it never re-issues work
/// (Options::reissue is taken as off): a body without results acts by its side effects, which a
/// copy would repeat. Each item is computed exactly once.
template <class Body>
requires(ItemBody<Body> || RangeBody<Body>) RunReport
    for_each(Transport& transport, std::size_t items, Body&& body, const Options& options = {}) {
    const detail::ComputeFn compute = [&](Range range, detail::RangeTiming& timing,
                                          detail::PieceSink& pieces) {
        detail::compute_without_results(body, range, timing, pieces);
    };
    Options once = options;
    once.reissue = false;
    if (options.on_progress) {  // the caller's callable itself, not a copy of it
        once.on_progress = [&options](std::size_t done, std::size_t total) { options.on_progress(done, total); };
    }
    return detail::run_resolving_auto(transport, items, compute, detail::DeliverFn{}, once,
                                      "none (for_each)");
}

}  // namespace wq
