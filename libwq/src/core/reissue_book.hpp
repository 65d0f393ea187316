#pragma once
// Internal: the coordinator's book of re-issued work (Options::reissue), after rDLB (A. Mohammed,
// A. Cavelan and F. M. Ciorba, "rDLB: A Novel Approach for Robust Dynamic Load Balancing of
// Scientific Applications with Parallel Independent Tasks", HPCS 2019, arXiv:1905.08073): once
// nothing is left to hand out and a rank is idle, it gets a copy of outstanding work, and the first
// copy of an item to arrive wins. rDLB needs no failure detection; neither does this book for the
// first copy of an item. It holds:
//  - the items not yet delivered, as segments in item order, each with the ranks computing a copy
//    of it (none at first: its holder is whoever the strategy gave it to, which the engine does
//    not know);
//  - which ranks are idle and which copies they hold.
// A copy goes to an idle rank from the lowest segment that has the fewest copies: the oldest
// outstanding work (the strategies hand items out in item order, or hold static blocks), in item
// order. It is the back part of that segment, half of it (all of a single item): the segment's
// holder works through it from the front, so that a holder that is slow, not stopped, meets the
// copy in the middle instead of both computing the same items. A segment whose copies are all
// held by ranks silent for longer than `silent` gets another copy, so a stopped copy holder is
// overtaken in turn; a segment held by live copy holders gets none: that would only duplicate work.

#include <chrono>
#include <cstddef>
#include <deque>
#include <map>
#include <optional>
#include <vector>

#include <wq/detail/clock.hpp>
#include <wq/range.hpp>

namespace wq::detail {

class ReissueBook {
public:
    using TimePoint = Clock::time_point;

    /// `ranks` in all; `silent`: how long a copy holder may be unheard before its copy counts for none.
    ReissueBook(int ranks, Clock::duration silent);

    /// True once begin() was called: from then on, deliveries must be told.
    [[nodiscard]] bool active() const noexcept { return _active; }
    /// Takes the items not yet delivered (`seen[i]` false) as the outstanding work.
    void begin(const std::vector<bool>& seen);
    /// Items of `range` were delivered: they are no longer outstanding.
    void delivered(Range range);

    /// A copy for idle rank `rank`, or nothing; `heard[r]` is when rank r was last heard from.
    /// The copy is recorded as held by `rank` until answered().
    std::optional<Range> grant(int rank, const std::vector<TimePoint>& heard, TimePoint now);
    /// `rank` answered its oldest copy (it has computed or dropped every item of it).
    void answered(int rank);
    /// The copies `rank` holds, oldest first.
    [[nodiscard]] const std::deque<Range>& held_by(int rank) const {
        return _held[static_cast<std::size_t>(rank)];
    }
    /// The ranks, other than `except`, holding a copy of an item of `range`.
    [[nodiscard]] std::vector<int> holders_of(Range range, int except) const;
    /// Items still outstanding.
    [[nodiscard]] std::size_t outstanding() const noexcept { return _outstanding; }

private:
    struct Segment {
        std::size_t end = 0;
        std::vector<int> copies;  // ranks holding a copy of the whole segment
    };
    // Splits the segment containing `item` so that one begins at it (if one contains it).
    void split_at(std::size_t item);
    [[nodiscard]] bool eligible(const Segment& segment, const std::vector<TimePoint>& heard,
                                TimePoint now) const;

    bool _active = false;
    Clock::duration _silent;
    std::map<std::size_t, Segment> _segments;  // by first item: the outstanding items
    std::size_t _outstanding = 0;
    std::vector<std::deque<Range>> _held;  // by rank: the copies it holds
};

}  // namespace wq::detail
