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
//
// Strategies that deal items out one by one (static_cyclic, random: `fragmented`) leave every
// outstanding segment a single item, and one item a copy costs a round trip per item; most of those
// copies, of the item the holder is computing now, only duplicate it. For them a copy is the back
// half of the run of single-item segments from the chosen one (a holder's share, which it works
// through from the front): one span, with the delivered items inside it to be skipped, so that one
// grant carries many items and the holder meets them last.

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

    /// A copy: the items of `span` that are not in `skip` (items already delivered, in order).
    struct Copy {
        Range span;
        std::vector<Range> skip;
        std::size_t items = 0;  ///< span's items outside skip
    };

    /// The most single-item segments one copy spans (so a grant is at most 64 KiB of skips).
    static constexpr std::size_t kMaxSpanSegments = 4096;

    /// `ranks` in all; `silent`: how long a copy holder may be unheard before its copy counts for none;
    /// `fragmented`: the strategy deals items out one by one, so copies span runs of single items.
    ReissueBook(int ranks, Clock::duration silent, bool fragmented = false);

    /// True once begin() was called: from then on, deliveries must be told.
    [[nodiscard]] bool active() const noexcept { return _active; }
    /// Takes the items not yet delivered (`seen[i]` false) as the outstanding work.
    void begin(const std::vector<bool>& seen);
    /// Items of `range` were delivered: they are no longer outstanding.
    void delivered(Range range);

    /// A copy for idle rank `rank`, or nothing; `heard[r]` is when rank r was last heard from.
    /// The copy is recorded as held by `rank` until answered().
    std::optional<Copy> grant(int rank, const std::vector<TimePoint>& heard, TimePoint now);
    /// `rank` answered its oldest copy (it has computed or dropped every item of it).
    void answered(int rank);
    /// The spans of the copies `rank` holds, oldest first.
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

    [[nodiscard]] bool copyable(const Segment& segment, int rank, const std::vector<TimePoint>& heard,
                                TimePoint now) const;

    bool _active = false;
    Clock::duration _silent;
    bool _fragmented;
    std::map<std::size_t, Segment> _segments;  // by first item: the outstanding items
    std::size_t _outstanding = 0;
    std::vector<std::deque<Range>> _held;  // by rank: the copies it holds
};

}  // namespace wq::detail
