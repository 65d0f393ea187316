#pragma once
// Internal: the items a run computes, when they are not all of 0..n-1. A run resumed from a journal
// (journal.hpp) computes only the items the journal lacks; the strategies still schedule a plain
// index space 0..m-1 (the "run's items"), which this map lays over the missing runs of the caller's
// items in order. The worker turns a range of run items into ranges of caller items for the body,
// and the coordinator turns a result piece's range back, so no strategy knows of it. Empty (the
// identity) for every run without a journal to resume.

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <wq/error.hpp>
#include <wq/range.hpp>

namespace wq::detail {

class ItemMap {
public:
    /// The identity over any number of items.
    ItemMap() = default;
    /// The run's items are the items of `runs` (ascending, disjoint, non-empty), in order.
    explicit ItemMap(std::vector<Range> runs) : _runs(std::move(runs)), _remapped(true) {
        std::size_t start = 0;
        for (const Range& run : _runs) {
            _starts.push_back(start);
            start += run.count;
        }
        _size = start;
    }

    /// False for the identity.
    [[nodiscard]] bool remapped() const noexcept { return _remapped; }
    /// The caller's ranges that the run computes (empty for the identity).
    [[nodiscard]] const std::vector<Range>& runs() const noexcept { return _runs; }
    /// The number of run items (only if remapped()).
    [[nodiscard]] std::size_t size() const noexcept { return _size; }

    /// Calls `take(run_range, caller_range)` for the pieces of run range `range` that are contiguous
    /// in the caller's items, in order.
    template <class Take>
    void split(Range range, Take&& take) const {
        if (!_remapped) {
            take(range, range);
            return;
        }
        std::size_t first = range.first;
        const std::size_t end = range.end();
        while (first < end) {
            const std::size_t k = run_of(first);
            const std::size_t offset = first - _starts[k];
            const std::size_t count = std::min(end - first, _runs[k].count - offset);
            take(Range{first, count}, Range{_runs[k].first + offset, count});
            first += count;
        }
    }

    /// The caller's items of non-empty run range `range`, which must lie within one run.
    [[nodiscard]] Range to_caller(Range range) const {
        if (!_remapped)
            return range;
        const std::size_t k = run_of(range.first);
        const std::size_t offset = range.first - _starts[k];
        if (offset + range.count > _runs[k].count)
            throw ProtocolError("a result piece spans items that are not contiguous in the caller's order");
        return Range{_runs[k].first + offset, range.count};
    }

    /// The run items of non-empty caller range `range`, which must lie within one run.
    [[nodiscard]] Range to_run(Range range) const {
        if (!_remapped)
            return range;
        const auto it = std::upper_bound(_runs.begin(), _runs.end(), range.first,
                                         [](std::size_t item, const Range& run) { return item < run.first; });
        if (it == _runs.begin() || range.end() > std::prev(it)->end())
            throw ProtocolError("a result piece of items the run does not compute");
        const auto k = static_cast<std::size_t>(it - _runs.begin()) - 1;
        return Range{_starts[k] + (range.first - _runs[k].first), range.count};
    }

    /// The caller's item of run item `item`.
    [[nodiscard]] std::size_t caller_item(std::size_t item) const {
        if (!_remapped)
            return item;
        const std::size_t k = run_of(item);
        return _runs[k].first + (item - _starts[k]);
    }

private:
    // The run that holds run item `item`.
    [[nodiscard]] std::size_t run_of(std::size_t item) const {
        const auto it = std::upper_bound(_starts.begin(), _starts.end(), item);
        if (it == _starts.begin() || item >= _size)
            throw ProtocolError("run item " + std::to_string(item) + " is outside the run's " +
                                std::to_string(_size) + " items");
        return static_cast<std::size_t>(it - _starts.begin()) - 1;
    }

    std::vector<Range> _runs;
    std::vector<std::size_t> _starts;  // the run item of each run's first item
    std::size_t _size = 0;
    bool _remapped = false;
};

/// The map of a resumed run's go message (`list`, decoded from the coordinator's bytes) for a run
/// over `items` caller items. Throws ProtocolError unless its runs are non-empty, ascending,
/// disjoint and within 0..items-1: a map built from anything else would send the body items the
/// caller never asked for.
[[nodiscard]] inline ItemMap item_map_of(std::vector<Range> runs, std::size_t items) {
    std::size_t end = 0;
    for (const Range& run : runs) {
        if (run.count == 0 || run.first < end || run.first > items || run.count > items - run.first)
            throw ProtocolError("the coordinator's go holds an invalid list of items to compute");
        end = run.end();
    }
    return ItemMap(std::move(runs));
}

}  // namespace wq::detail
