// The coordinator's book of re-issued work (core/reissue_book.hpp), alone: which items a copy holds.
// A contiguous share is copied from the back half of its lowest segment; a share dealt out item by
// item (static_cyclic, random) in spans over runs of single items, with the delivered items inside
// a span listed to be skipped, so that one grant carries many items.

#include "core/reissue_book.hpp"

#include <chrono>
#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

namespace {

using wq::Range;
using wq::detail::Clock;
using wq::detail::ReissueBook;

constexpr int kRanks = 2;
constexpr auto kSilent = std::chrono::seconds(1);

// Items [0, items) with every odd one delivered: static_cyclic at 2 ranks after rank 1's share.
std::vector<bool> odd_items_delivered(std::size_t items) {
    std::vector<bool> seen(items, false);
    for (std::size_t item = 1; item < items; item += 2)
        seen[item] = true;
    return seen;
}

// Every rank heard from just now: no copy holder is silent.
std::vector<Clock::time_point> heard_now(Clock::time_point now) {
    return std::vector<Clock::time_point>(kRanks, now);
}

TEST(ReissueBookTest, a_contiguous_share_is_copied_from_the_back_half_of_its_lowest_segment) {
    ReissueBook book(kRanks, kSilent);
    std::vector<bool> seen(100, true);
    for (std::size_t item = 20; item < 40; ++item)
        seen[item] = false;
    book.begin(seen);
    const auto now = Clock::now();
    const auto copy = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(copy);
    EXPECT_EQ(copy->span.first, 30U);
    EXPECT_EQ(copy->span.count, 10U);
    EXPECT_TRUE(copy->skip.empty());
    EXPECT_EQ(copy->items, 10U);
}

TEST(ReissueBookTest, without_fragmented_a_single_item_segment_is_copied_alone) {
    ReissueBook book(kRanks, kSilent, /*fragmented=*/false);
    book.begin(odd_items_delivered(100));
    const auto now = Clock::now();
    const auto copy = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(copy);
    EXPECT_EQ(copy->span.first, 0U);
    EXPECT_EQ(copy->span.count, 1U);
    EXPECT_EQ(copy->items, 1U);
}

TEST(ReissueBookTest, a_share_dealt_item_by_item_is_copied_as_one_span_over_the_back_half_of_its_run) {
    ReissueBook book(kRanks, kSilent, /*fragmented=*/true);
    book.begin(odd_items_delivered(100));  // outstanding: 0, 2, ..., 98 (50 items)
    const auto now = Clock::now();
    const auto copy = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(copy);
    // The back 25 of the 50: items 50, 52, ..., 98, the delivered odd ones between them skipped.
    EXPECT_EQ(copy->span.first, 50U);
    EXPECT_EQ(copy->span.end(), 99U);
    EXPECT_EQ(copy->items, 25U);
    ASSERT_EQ(copy->skip.size(), 24U);
    for (std::size_t k = 0; k < copy->skip.size(); ++k) {
        EXPECT_EQ(copy->skip[k].first, 51 + 2 * k);
        EXPECT_EQ(copy->skip[k].count, 1U);
    }
    EXPECT_EQ(book.held_by(1).size(), 1U);
    EXPECT_EQ(book.holders_of(Range{60, 1}, 0), std::vector<int>{1});
    EXPECT_TRUE(book.holders_of(Range{48, 1}, 0).empty());

    // Another idle rank gets the back half of the front run, which has no copy yet.
    ReissueBook three(3, kSilent, /*fragmented=*/true);
    three.begin(odd_items_delivered(100));
    const std::vector<Clock::time_point> heard(3, now);
    ASSERT_TRUE(three.grant(1, heard, now));
    const auto second = three.grant(2, heard, now);
    ASSERT_TRUE(second);
    EXPECT_EQ(second->span.first, 26U);
    EXPECT_EQ(second->span.end(), 49U);
    EXPECT_EQ(second->items, 12U);
}

TEST(ReissueBookTest, a_span_covers_at_most_its_bound_of_segments_and_stops_at_a_longer_one) {
    ReissueBook book(kRanks, kSilent, /*fragmented=*/true);
    const std::size_t items = 4 * ReissueBook::kMaxSpanSegments;
    book.begin(odd_items_delivered(items));
    const auto now = Clock::now();
    const auto copy = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(copy);
    EXPECT_EQ(copy->items, ReissueBook::kMaxSpanSegments / 2);
    EXPECT_EQ(copy->span.end(), 2 * ReissueBook::kMaxSpanSegments - 1);

    // A run ends where a segment of several items begins: 0, 2, 4, then 5..9 together.
    ReissueBook mixed(kRanks, kSilent, /*fragmented=*/true);
    std::vector<bool> seen(10, true);
    for (std::size_t item : {0, 2, 4, 5, 6, 7, 8, 9})
        seen[item] = false;
    mixed.begin(seen);
    const auto run = mixed.grant(1, heard_now(now), now);
    ASSERT_TRUE(run);
    EXPECT_EQ(run->span.first, 2U);
    EXPECT_EQ(run->span.count, 1U);  // the back 1 of the run {0, 2}: 4 begins the segment 4..9
}

TEST(ReissueBookTest, an_answered_span_is_held_no_longer_and_its_undelivered_items_are_copied_again) {
    ReissueBook book(kRanks, kSilent, /*fragmented=*/true);
    book.begin(odd_items_delivered(20));  // outstanding: 0, 2, ..., 18
    auto now = Clock::now();
    const auto copy = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(copy);
    EXPECT_EQ(copy->span.first, 10U);
    book.delivered(Range{10, 1});
    book.delivered(Range{12, 1});
    EXPECT_EQ(book.outstanding(), 8U);
    book.answered(1);
    EXPECT_TRUE(book.held_by(1).empty());
    // Its items 14..18 had no copy delivered: with the copy answered they count as uncopied again,
    // and the lowest uncopied run is the whole 0..8, 14..18.
    const auto again = book.grant(1, heard_now(now), now);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->items, 4U);
    EXPECT_EQ(again->span.first, 8U);
    EXPECT_EQ(again->span.end(), 19U);
    ASSERT_EQ(again->skip.size(), 3U);
    EXPECT_EQ(again->skip[0].first, 9U);
    EXPECT_EQ(again->skip[0].count, 5U);  // 9..13: 9, 11, 13 delivered by rank 1, 10 and 12 by the copy
}

}  // namespace
