#include "reissue_book.hpp"

#include <algorithm>

namespace wq::detail {

ReissueBook::ReissueBook(int ranks, Clock::duration silent, bool fragmented)
    : _silent(silent), _fragmented(fragmented), _held(static_cast<std::size_t>(ranks)) {}

void ReissueBook::begin(const std::vector<bool>& seen) {
    _active = true;
    for (std::size_t item = 0; item < seen.size();) {
        if (seen[item]) {
            ++item;
            continue;
        }
        const std::size_t first = item;
        while (item < seen.size() && !seen[item])
            ++item;
        _segments.emplace(first, Segment{item, {}});
        _outstanding += item - first;
    }
}

void ReissueBook::split_at(std::size_t item) {
    auto it = _segments.upper_bound(item);
    if (it == _segments.begin())
        return;
    --it;
    if (it->first == item || it->second.end <= item)
        return;
    Segment tail{it->second.end, it->second.copies};
    it->second.end = item;
    _segments.emplace(item, std::move(tail));
}

void ReissueBook::delivered(Range range) {
    if (!_active || range.empty())
        return;
    split_at(range.first);
    split_at(range.end());
    for (auto it = _segments.lower_bound(range.first); it != _segments.end() && it->first < range.end();) {
        _outstanding -= it->second.end - it->first;
        it = _segments.erase(it);
    }
}

bool ReissueBook::eligible(const Segment& segment, const std::vector<TimePoint>& heard, TimePoint now) const {
    return std::all_of(segment.copies.begin(), segment.copies.end(),
                       [&](int holder) { return now - heard[static_cast<std::size_t>(holder)] > _silent; });
}

bool ReissueBook::copyable(const Segment& segment, int rank, const std::vector<TimePoint>& heard,
                           TimePoint now) const {
    // Never two copies on one rank.
    return std::find(segment.copies.begin(), segment.copies.end(), rank) == segment.copies.end() &&
           eligible(segment, heard, now);
}

std::optional<ReissueBook::Copy> ReissueBook::grant(int rank, const std::vector<TimePoint>& heard,
                                                    TimePoint now) {
    // The lowest copyable segment among those with the fewest copies.
    auto best = _segments.end();
    for (auto it = _segments.begin(); it != _segments.end(); ++it) {
        const Segment& segment = it->second;
        if (!copyable(segment, rank, heard, now))
            continue;
        if (best == _segments.end() || segment.copies.size() < best->second.copies.size())
            best = it;
        if (segment.copies.empty())
            break;  // none can have fewer
    }
    if (best == _segments.end())
        return std::nullopt;
    const std::size_t first = best->first;
    const std::size_t count = best->second.end - first;
    Copy copy;
    if (_fragmented && count == 1) {
        // The run of single items from it with as many copies, and its back half.
        std::vector<std::map<std::size_t, Segment>::iterator> run{best};
        for (auto it = std::next(best); it != _segments.end() && run.size() < kMaxSpanSegments; ++it) {
            if (it->second.end - it->first != 1 || it->second.copies.size() != best->second.copies.size() ||
                !copyable(it->second, rank, heard, now))
                break;
            run.push_back(it);
        }
        const std::size_t from = run.size() - (run.size() == 1 ? 1 : run.size() / 2);
        const std::size_t span_first = run[from]->first;
        copy.span = Range{span_first, run.back()->second.end - span_first};
        for (std::size_t k = from; k < run.size(); ++k) {
            run[k]->second.copies.push_back(rank);
            if (k > from && run[k - 1]->second.end < run[k]->first)
                copy.skip.push_back(Range{run[k - 1]->second.end, run[k]->first - run[k - 1]->second.end});
        }
        copy.items = run.size() - from;
    } else {
        const std::size_t take = count == 1 ? 1 : count / 2;
        const std::size_t start = first + count - take;
        split_at(start);
        _segments.at(start).copies.push_back(rank);
        copy.span = Range{start, take};
        copy.items = take;
    }
    _held[static_cast<std::size_t>(rank)].push_back(copy.span);
    return copy;
}

void ReissueBook::answered(int rank) {
    auto& held = _held[static_cast<std::size_t>(rank)];
    if (held.empty())
        return;
    const Range range = held.front();
    held.pop_front();
    // Whatever of it is still outstanding (its pieces may have come after another copy's) is no
    // longer held by `rank`.
    split_at(range.first);
    split_at(range.end());
    for (auto it = _segments.lower_bound(range.first); it != _segments.end() && it->first < range.end();
         ++it) {
        auto& copies = it->second.copies;
        copies.erase(std::remove(copies.begin(), copies.end(), rank), copies.end());
    }
}

std::vector<int> ReissueBook::holders_of(Range range, int except) const {
    std::vector<int> holders;
    for (std::size_t r = 0; r < _held.size(); ++r) {
        if (static_cast<int>(r) == except)
            continue;
        for (const Range& copy : _held[r]) {
            if (copy.first < range.end() && range.first < copy.end()) {
                holders.push_back(static_cast<int>(r));
                break;
            }
        }
    }
    return holders;
}

}  // namespace wq::detail
