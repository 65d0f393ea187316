#pragma once
/// @file
/// The type-erased core that wq/run.hpp's templates call: results are bytes here, so the strategies,
/// the protocol and the transport are compiled once, in the library, for every result type.

#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <wq/detail/result_encoding.hpp>
#include <wq/options.hpp>
#include <wq/range.hpp>
#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq::detail {

/// Thrown out of a compute function when the body throws: `item` is the item whose call threw (for a
/// range body, the first item of that call), what() what it said. Every result before `item` has
/// been handed to the sink by then, so the items from `item` on are exactly the ones not computed.
class BodyFailure : public std::runtime_error {
public:
    BodyFailure(std::size_t failed_item, const std::string& what)
        : std::runtime_error(what), item(failed_item) {}
    std::size_t item;
};

/// Calls `call()`, the body's call for `item`, turning what it throws into a BodyFailure.
template <class Call>
decltype(auto) call_body(std::size_t item, Call&& call) {
    try {
        return call();
    } catch (const std::exception& e) {
        throw BodyFailure(item, e.what());
    } catch (...) {
        throw BodyFailure(item, "the body threw an exception that is not a std::exception");
    }
}

/// What the computing side measured over one range, for the adaptive chunk policies and the costs.
struct RangeTiming {
    double sum_sq_item_s = 0.0;  ///< Sum of squared per-item times; < 0 if only the total is known.
    /// If set (Options::record_costs), the compute function appends each item's time, in item order,
    /// calling a range body once per item to measure it.
    std::vector<double>* item_s = nullptr;
};

/// Where a compute function puts the encoded results of a range: in pieces, in item order, that
/// together cover the range, each as small as max_bytes() allows (at least one item a piece).
class PieceSink {
public:
    virtual ~PieceSink() = default;
    /// The bound on a piece's bytes (Options::max_message_bytes).
    [[nodiscard]] virtual std::size_t max_bytes() const = 0;
    /// Takes the encoded results of `range` (empty bytes for a body without results); `last` marks
    /// the piece that ends the range.
    virtual void piece(Range range, Bytes bytes, bool last) = 0;
    /// Called after each call of the body: where an inline coordinator does its work.
    virtual void between_items() {}
    /// The most items one call of a range body may take: 1 on rank 0 when its coordinator runs
    /// inline (so that it answers other ranks after every item), unlimited elsewhere.
    [[nodiscard]] virtual std::size_t max_items_per_call() const { return static_cast<std::size_t>(-1); }
    /// Asked between two calls of the body: true to end the range there (Options::reissue: the
    /// rest was delivered from another copy). The compute function then hands over what it has as
    /// the last piece and returns; the items after it are not computed.
    [[nodiscard]] virtual bool stop_requested() { return false; }
};

/// Computes the items of a range and hands their encoded results to the sink.
using ComputeFn = std::function<void(Range, RangeTiming&, PieceSink&)>;
/// On rank 0: receives the encoded results of a range. Called from one thread at a time.
using DeliverFn = std::function<void(Range, std::span<const std::byte>)>;

/// Runs one distributed loop over items 0..items-1 on every rank of `transport`. Collective: every rank
/// calls it with the same items and options. Rank 0 gets every range's results through `deliver`
/// (other ranks may pass an empty function) and the full report; other ranks get their own entry.
/// `result_encoding` names the results' type and encoding (encoding_name()), which a resume journal
/// must match, and tells how their pieces divide into items (result_encoding_of()).
RunReport run_erased(Transport& transport, std::size_t items, const ComputeFn& compute,
                     const DeliverFn& deliver, const Options& options, const ResultEncoding& result_encoding);

/// Between runs: rank 0's `bytes` on every rank. Collective; rank 0 passes the bytes (and gets them
/// back), the other ranks pass nothing and wait for them without spinning. Point to point through
/// the worker mailboxes, which are empty between runs.
Bytes share_from_rank0(Transport& transport, Bytes bytes);

/// Between runs, on rank 0 instead of share_from_rank0(): tells every other rank that rank 0 failed
/// with `text`, so that their share_from_rank0() throws wq::AbortedError instead of waiting forever.
void share_failure_from_rank0(Transport& transport, const std::string& text);

}  // namespace wq::detail
