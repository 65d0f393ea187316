// Hostile messages: every decoder of the wire format (messages.hpp, the result codec, the item map of
// a resumed run's go, wq::expand's tasks and outcomes) refuses truncated, oversized and malformed
// payloads with wq::ProtocolError, and never allocates for a count before the bytes are there to
// back it. Valid messages still decode to what was encoded.

#include "core/messages.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/detail/codec.hpp>
#include <wq/error.hpp>
#include <wq/expand.hpp>
#include <wq/inprocess_transport.hpp>
#include <wq/wq.hpp>

#include "core/item_map.hpp"
#include "core/run_context.hpp"
#include "strategy/adaptive.hpp"

namespace {

using namespace wq::detail;
using wq::Bytes;
using wq::ProtocolError;
using wq::Range;
using Payload = std::span<const std::byte>;

constexpr std::uint64_t kHuge = std::uint64_t{1} << 61;
constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();

Bytes u64s(std::initializer_list<std::uint64_t> values) {
    Writer writer;
    for (const std::uint64_t value : values)
        writer.put(value);
    return std::move(writer).take();
}

Bytes with_byte(Bytes bytes, std::uint8_t extra) {
    bytes.push_back(std::byte{extra});
    return bytes;
}

// Every proper prefix of `full` is refused, and so is `full` with one byte more; `full` itself decodes.
void expect_only_whole_accepted(const Bytes& full, const std::function<void(Payload)>& decode) {
    EXPECT_NO_THROW(decode(full));
    for (std::size_t size = 0; size < full.size(); ++size)
        EXPECT_THROW(decode(Payload(full).first(size)), ProtocolError) << "truncated to " << size << " bytes";
    EXPECT_THROW(decode(with_byte(full, 0)), ProtocolError) << "one trailing byte";
}

// ---- messages.hpp ----------------------------------------------------------------------------------

TEST(MessagesTest, hello_refuses_truncation_trailing_bytes_and_huge_counts) {
    const Hello hello{"", {{"strategy", "master_worker"}, {"items", "100"}}};
    const Bytes bytes = hello.encode();
    const Hello back = Hello::decode(bytes);
    ASSERT_EQ(back.settings.size(), 2U);
    EXPECT_EQ(back.settings[1].value, "100");
    expect_only_whole_accepted(bytes, [](Payload p) { (void)Hello::decode(p); });
    // No problem text, then 2^61 settings in 16 bytes.
    EXPECT_THROW((void)Hello::decode(u64s({0, kHuge, 0, 0})), ProtocolError);
    // A text that claims more bytes than the message has.
    EXPECT_THROW((void)Hello::decode(u64s({kMax})), ProtocolError);
}

TEST(MessagesTest, config_problem_and_failure_refuse_truncation_and_trailing_bytes) {
    expect_only_whole_accepted(ConfigProblem{"bad"}.encode(),
                               [](Payload p) { (void)ConfigProblem::decode(p); });
    expect_only_whole_accepted(Failure{3, "boom"}.encode(), [](Payload p) { (void)Failure::decode(p); });
    EXPECT_EQ(Failure::decode(Failure{3, "boom"}.encode()).text, "boom");
}

TEST(MessagesTest, result_piece_refuses_short_trailers_huge_notes_and_wrapping_ranges) {
    const Bytes note = u64s({7});
    const Bytes piece = ResultPiece::encode(Range{10, 2}, note, u64s({1, 2}));
    const ResultPiece back = ResultPiece::decode(piece);
    EXPECT_EQ(back.range.first, 10U);
    EXPECT_EQ(back.range.count, 2U);
    EXPECT_EQ(back.results.size(), 16U);
    EXPECT_EQ(back.note.size(), 8U);
    for (std::size_t size = 0; size < 24; ++size)
        EXPECT_THROW((void)ResultPiece::decode(Payload(piece).first(size)), ProtocolError);
    EXPECT_THROW((void)ResultPiece::decode(u64s({0, 1, 1})), ProtocolError) << "a note beyond the message";
    EXPECT_THROW((void)ResultPiece::decode(u64s({0, 1, kMax})), ProtocolError) << "a note of 2^64-1 bytes";
    EXPECT_THROW((void)ResultPiece::decode(u64s({kMax, 2, 0})), ProtocolError) << "a range that wraps";
}

TEST(MessagesTest, done_refuses_truncation_huge_arrays_and_unknown_trace_kinds) {
    Done done;
    done.stats.rank = 2;
    done.events.push_back(wq::TraceEvent{1, 2, 3, 4, 2, 0, -1, -1, wq::TraceKind::steal});
    done.costs.push_back(MeasuredCost{5, 0.25});
    const Bytes bytes = done.encode();
    const Done back = Done::decode(bytes);
    EXPECT_EQ(back.stats.rank, 2);
    ASSERT_EQ(back.events.size(), 1U);
    EXPECT_EQ(back.events[0].kind, wq::TraceKind::steal);
    expect_only_whole_accepted(bytes, [](Payload p) { (void)Done::decode(p); });

    // The same message with the event's kind set past the last one.
    Done odd = done;
    odd.events[0].kind = static_cast<wq::TraceKind>(static_cast<int>(wq::TraceKind::duplicate) + 1);
    EXPECT_THROW((void)Done::decode(odd.encode()), ProtocolError);
    Done wrapping = done;
    wrapping.events[0].first = kMax;
    EXPECT_THROW((void)Done::decode(wrapping.encode()), ProtocolError);

    // 2^61 events announced in a message that holds none: refused before anything is reserved.
    Done empty;
    Bytes huge = empty.encode();
    const std::size_t events_count_at = huge.size() - 2 * sizeof(std::uint64_t);
    std::memcpy(huge.data() + events_count_at, &kHuge, sizeof kHuge);
    EXPECT_THROW((void)Done::decode(huge), ProtocolError);
}

TEST(MessagesTest, item_failed_refuses_bad_flags_and_items_outside_its_unit) {
    const ItemFailed failed{Range{4, 3}, 5, true, "boom"};
    const ItemFailed back = ItemFailed::decode(failed.encode());
    EXPECT_TRUE(back.from_retry);
    EXPECT_EQ(back.item, 5U);
    expect_only_whole_accepted(failed.encode(), [](Payload p) { (void)ItemFailed::decode(p); });

    Bytes bad_flag = failed.encode();
    bad_flag[3 * sizeof(std::uint64_t)] = std::byte{2};
    EXPECT_THROW((void)ItemFailed::decode(bad_flag), ProtocolError);
    EXPECT_THROW((void)ItemFailed::decode(ItemFailed{Range{4, 3}, 7, false, ""}.encode()), ProtocolError);
    EXPECT_THROW((void)ItemFailed::decode(ItemFailed{Range{4, 3}, 3, false, ""}.encode()), ProtocolError);
    EXPECT_THROW((void)ItemFailed::decode(ItemFailed{Range{4, 0}, 4, false, ""}.encode()), ProtocolError);
}

TEST(MessagesTest, retry_ask_refuses_items_outside_its_unit_and_wrapping_units) {
    expect_only_whole_accepted(RetryAsk{Range{4, 3}, 6}.encode(),
                               [](Payload p) { (void)RetryAsk::decode(p); });
    EXPECT_THROW((void)RetryAsk::decode(RetryAsk{Range{4, 3}, 7}.encode()), ProtocolError);
    EXPECT_THROW((void)RetryAsk::decode(u64s({kMax, 2, kMax})), ProtocolError);
}

TEST(MessagesTest, copy_ask_keeps_its_skips_and_refuses_skips_out_of_order_or_outside_its_span) {
    const CopyAsk ask{Range{10, 9}, {Range{11, 1}, Range{13, 2}}};
    const CopyAsk back = CopyAsk::decode(ask.encode());
    EXPECT_EQ(back.span.first, 10U);
    EXPECT_EQ(back.span.count, 9U);
    ASSERT_EQ(back.skip.size(), 2U);
    EXPECT_EQ(back.skip[1].first, 13U);
    EXPECT_EQ(back.skip[1].count, 2U);
    expect_only_whole_accepted(ask.encode(), [](Payload p) { (void)CopyAsk::decode(p); });
    EXPECT_THROW((void)CopyAsk::decode(CopyAsk{Range{10, 9}, {Range{13, 2}, Range{11, 1}}}.encode()),
                 ProtocolError);
    EXPECT_THROW((void)CopyAsk::decode(CopyAsk{Range{10, 9}, {Range{12, 2}, Range{13, 1}}}.encode()),
                 ProtocolError);
    EXPECT_THROW((void)CopyAsk::decode(CopyAsk{Range{10, 9}, {Range{18, 2}}}.encode()), ProtocolError);
    EXPECT_THROW((void)CopyAsk::decode(CopyAsk{Range{10, 9}, {Range{12, 0}}}.encode()), ProtocolError);
    EXPECT_THROW((void)CopyAsk::decode(CopyAsk{Range{10, 0}, {}}.encode()), ProtocolError);
    EXPECT_THROW((void)CopyAsk::decode(u64s({10, 9, kMax})), ProtocolError);
}

TEST(MessagesTest, fixed_size_messages_refuse_every_other_size) {
    expect_only_whole_accepted(ChunkAsk{{3, 0.5, 0.1}}.encode(),
                               [](Payload p) { (void)ChunkAsk::decode(p); });
    expect_only_whole_accepted(ChunkGrant{Range{1, 2}}.encode(),
                               [](Payload p) { (void)ChunkGrant::decode(p); });
    expect_only_whole_accepted(StealReply{Range{1, 2}, 3}.encode(),
                               [](Payload p) { (void)StealReply::decode(p); });
    expect_only_whole_accepted(ReleaseAsk{9}.encode(), [](Payload p) { (void)ReleaseAsk::decode(p); });
    EXPECT_THROW((void)ChunkGrant::decode(u64s({kMax, 1})), ProtocolError);
    EXPECT_THROW((void)StealReply::decode(u64s({2, kMax, 0})), ProtocolError);
}

TEST(MessagesTest, group_messages_round_trip_and_refuse_every_other_size) {
    const BatchAsk batch{{MemberTiming{4, {3, 0.5, 0.1}}, MemberTiming{5, {1, 0.25, 0.0625}}}};
    expect_only_whole_accepted(batch.encode(), [](Payload p) { (void)BatchAsk::decode(p); });
    const BatchAsk back = BatchAsk::decode(batch.encode());
    ASSERT_EQ(back.members.size(), 2U);
    EXPECT_EQ(back.members[1].worker, 5);
    EXPECT_EQ(back.members[1].total.items, 1U);
    EXPECT_EQ(back.members[1].total.busy_s, 0.25);
    EXPECT_TRUE(BatchAsk::decode(BatchAsk{}.encode()).members.empty());
    EXPECT_THROW((void)BatchAsk::decode(u64s({kMax})), ProtocolError);  // a count beyond the bytes

    const GroupAsk ask{true, {7, 1.5, 0.5}};
    expect_only_whole_accepted(ask.encode(), [](Payload p) { (void)GroupAsk::decode(p); });
    const GroupAsk ask_back = GroupAsk::decode(ask.encode());
    EXPECT_TRUE(ask_back.after_chunk);
    EXPECT_EQ(ask_back.last.items, 7U);
    EXPECT_FALSE(GroupAsk::decode(GroupAsk{}.encode()).after_chunk);
    Bytes bad_flag = ask.encode();
    bad_flag[0] = std::byte{2};
    EXPECT_THROW((void)GroupAsk::decode(bad_flag), ProtocolError);
}

TEST(MessagesTest, relay_bundles_and_byes_round_trip_and_refuse_every_other_size) {
    RelayBundle bundle;
    bundle.entries.push_back({4, tag_value(Tag::hello), Hello{"", {{"items", "10"}}}.encode()});
    bundle.entries.push_back({5, tag_value(Tag::hello), {}});  // "the same as the relay's own"
    bundle.entries.push_back({5, tag_value(Tag::result), ResultPiece::encode(Range{3, 1}, {}, Bytes(8))});
    const Bytes wire = bundle.encode();
    expect_only_whole_accepted(wire, [](Payload p) { (void)RelayBundle::decode(p); });
    const RelayBundle back = RelayBundle::decode(wire);
    ASSERT_EQ(back.entries.size(), 3U);
    EXPECT_EQ(back.entries[0].source, 4);
    EXPECT_EQ(back.entries[0].payload, bundle.entries[0].payload);
    EXPECT_TRUE(back.entries[1].payload.empty());
    EXPECT_EQ(back.entries[2].tag, tag_value(Tag::result));
    EXPECT_EQ(ResultPiece::decode(back.entries[2].payload).range.first, 3U);
    EXPECT_TRUE(RelayBundle::decode(RelayBundle{}.encode()).entries.empty());
    EXPECT_THROW((void)RelayBundle::decode(u64s({kMax})), ProtocolError);  // a count beyond the bytes
    // An entry announcing more bytes than the bundle holds.
    Writer writer;
    writer.put<std::uint64_t>(1).put<std::int32_t>(4).put<std::int32_t>(1).put<std::uint64_t>(kHuge);
    EXPECT_THROW((void)RelayBundle::decode(std::move(writer).take()), ProtocolError);

    const Bye bye{{0, 3, 1}};
    expect_only_whole_accepted(bye.encode(), [](Payload p) { (void)Bye::decode(p); });
    EXPECT_EQ(Bye::decode(bye.encode()).sent, bye.sent);
    EXPECT_THROW((void)Bye::decode(u64s({kHuge})), ProtocolError);
}

TEST(MessagesTest, range_list_refuses_truncation_huge_counts_and_wrapping_ranges) {
    const RangeList list{{Range{0, 2}, Range{5, 1}}};
    EXPECT_EQ(RangeList::decode(list.encode()).ranges.size(), 2U);
    expect_only_whole_accepted(list.encode(), [](Payload p) { (void)RangeList::decode(p); });
    EXPECT_THROW((void)RangeList::decode(u64s({kHuge})), ProtocolError);
    EXPECT_THROW((void)RangeList::decode(u64s({kMax, 0, 0})), ProtocolError);
    EXPECT_THROW((void)RangeList::decode(u64s({1, 7, kMax})), ProtocolError);
}

// ---- Receivers: a well-formed message of items outside the run ------------------------------------

TEST(ReceiverTest, adaptive_worker_refuses_items_outside_the_run) {
    // Rank 1 of two over 4 items; before it starts, the "coordinator" hands it items 3 and 4.
    wq::InProcessWorld world(2);
    wq::InProcessTransport coordinator(world, 0);
    wq::InProcessTransport worker(world, 1);
    coordinator.send(1, wq::Mailbox::worker, tag_value(Tag::ad_items), RangeList{{Range{3, 2}}}.encode());
    wq::Options options;
    options.strategy = "adaptive";
    std::vector<std::size_t> computed;
    const ComputeFn compute = [&](Range range, RangeTiming&, PieceSink& sink) {
        for (std::size_t item = range.first; item < range.end(); ++item)
            computed.push_back(item);
        sink.piece(range, {}, true);
    };
    WorkerContext context(worker, 4, options, compute, WorkerLayout{0, 2}, nullptr);
    EXPECT_THROW(Adaptive().work(context), ProtocolError);
    for (const std::size_t item : computed)
        EXPECT_LT(item, 4U) << "the body was given an item outside the run";
}

// ---- item_map.hpp: the go of a resumed run ---------------------------------------------------------

TEST(ItemMapTest, item_map_of_refuses_empty_unordered_overlapping_and_outside_runs) {
    EXPECT_EQ(item_map_of({Range{1, 2}, Range{5, 5}}, 10).size(), 7U);
    EXPECT_THROW((void)item_map_of({Range{1, 0}}, 10), ProtocolError) << "an empty run";
    EXPECT_THROW((void)item_map_of({Range{5, 1}, Range{1, 1}}, 10), ProtocolError) << "descending";
    EXPECT_THROW((void)item_map_of({Range{1, 3}, Range{2, 1}}, 10), ProtocolError) << "overlapping";
    EXPECT_THROW((void)item_map_of({Range{8, 3}}, 10), ProtocolError) << "beyond the run's items";
    EXPECT_THROW((void)item_map_of({Range{10, 1}}, 10), ProtocolError) << "starting at the end";
    EXPECT_THROW((void)item_map_of({Range{3, kMax - 2}}, 10), ProtocolError) << "a count that wraps";
}

TEST(ItemMapTest, pieces_outside_the_map_are_refused) {
    const ItemMap map = item_map_of({Range{1, 2}, Range{5, 5}}, 10);
    EXPECT_EQ(map.to_caller(Range{2, 3}).first, 5U);  // run items 2.. are caller items 5..
    EXPECT_THROW((void)map.to_caller(Range{1, 2}), ProtocolError) << "across two runs";
    EXPECT_THROW((void)map.to_caller(Range{7, 1}), ProtocolError) << "past the run's items";
    EXPECT_THROW((void)map.to_run(Range{3, 1}), ProtocolError) << "an item the run does not compute";
    EXPECT_THROW((void)map.to_run(Range{0, 1}), ProtocolError) << "before the first run";
    EXPECT_THROW((void)map.caller_item(7), ProtocolError);
}

// ---- wq/detail/codec.hpp ---------------------------------------------------------------------------

template <class R>
std::size_t decoded_count(Payload bytes, std::size_t count) {
    std::size_t taken = 0;
    decode_results<R>(bytes, count, [&](std::size_t, R&&) { ++taken; });
    return taken;
}

template <class R>
Bytes encoded(const std::vector<R>& values) {
    ResultEncoder<R> encoder;
    for (const R& value : values)
        encoder.add(value);
    return encoder.take();
}

TEST(CodecTest, raw_results_refuse_counts_whose_size_wraps_around) {
    // 2^61 doubles are 2^64 bytes, which wraps to 0: an empty message must not pass as them.
    EXPECT_THROW((void)decoded_count<double>(Payload{}, kHuge), ProtocolError);
    const Bytes two = encoded<double>({1.0, 2.0});
    EXPECT_EQ(decoded_count<double>(two, 2), 2U);
    EXPECT_THROW((void)decoded_count<double>(two, 3), ProtocolError);
    EXPECT_THROW((void)decoded_count<double>(two, 1), ProtocolError);
    EXPECT_THROW((void)decoded_count<double>(Payload(two).first(15), 2), ProtocolError);
}

TEST(CodecTest, raw_vector_results_refuse_truncation_huge_lengths_and_trailing_bytes) {
    const Bytes bytes = encoded<std::vector<float>>({{1.0F, 2.0F}, {}, {3.0F}});
    EXPECT_EQ(decoded_count<std::vector<float>>(bytes, 3), 3U);
    expect_only_whole_accepted(bytes, [](Payload p) { (void)decoded_count<std::vector<float>>(p, 3); });
    EXPECT_THROW((void)decoded_count<std::vector<float>>(u64s({kHuge}), 1), ProtocolError);
    EXPECT_THROW((void)decoded_count<std::vector<float>>(u64s({0}), kHuge), ProtocolError);
}

TEST(CodecTest, archived_results_refuse_truncation_garbage_and_huge_lengths) {
    const Bytes bytes = encoded<std::string>({"one", "", "three"});
    EXPECT_EQ(decoded_count<std::string>(bytes, 3), 3U);
    expect_only_whole_accepted(bytes, [](Payload p) { (void)decoded_count<std::string>(p, 3); });
    // An archive of 8 bytes whose string claims 2^64-1 characters.
    EXPECT_THROW((void)decoded_count<std::string>(u64s({8, kMax}), 1), ProtocolError);
    EXPECT_THROW((void)decoded_count<std::string>(u64s({kMax}), 1), ProtocolError)
        << "an archive past the end";
}

TEST(CodecTest, archived_lengths_beyond_the_archive_are_refused_before_allocating) {
    // Found by fuzz/wire_fuzz.cpp (fuzz/corpus/wire/found_archive_string_3tb): an archive whose
    // string claims 3 TiB, which Boost's binary_iarchive allocated before reading a character (here
    // it threw std::bad_alloc; under AddressSanitizer it aborted).
    EXPECT_THROW((void)decoded_count<std::string>(u64s({8, std::uint64_t{3} << 40}), 1), ProtocolError);
    // A vector of 2^61 strings in 16 bytes.
    EXPECT_THROW((void)decoded_count<std::vector<std::string>>(u64s({16, kHuge, 0}), 1), ProtocolError);
    const Bytes strings = encoded<std::vector<std::string>>({{"a", "bc"}, {}});
    EXPECT_EQ(decoded_count<std::vector<std::string>>(strings, 2), 2U);
    expect_only_whole_accepted(strings,
                               [](Payload p) { (void)decoded_count<std::vector<std::string>>(p, 2); });
}

// ---- wq/expand.hpp ---------------------------------------------------------------------------------

TEST(ExpandWireTest, tasks_refuse_truncation_and_counts_beyond_the_message) {
    const Bytes tasks = encode_tasks<std::uint64_t>({4, 5, 6});
    EXPECT_EQ(decode_tasks<std::uint64_t>(tasks), (std::vector<std::uint64_t>{4, 5, 6}));
    expect_only_whole_accepted(tasks, [](Payload p) { (void)decode_tasks<std::uint64_t>(p); });
    EXPECT_THROW((void)decode_tasks<std::uint64_t>(u64s({kHuge})), ProtocolError);
    EXPECT_THROW((void)decode_tasks<std::vector<int>>(u64s({kHuge, 0})), ProtocolError);
}

TEST(ExpandWireTest, outcomes_refuse_truncation_and_bad_sizes) {
    const Bytes outcome = encode_outcome<std::uint64_t>(2.5, {7, 8});
    double result = 0.0;
    std::vector<std::uint64_t> children;
    decode_outcome<std::uint64_t>(outcome, result, children);
    EXPECT_EQ(result, 2.5);
    EXPECT_EQ(children, (std::vector<std::uint64_t>{7, 8}));
    expect_only_whole_accepted(outcome, [](Payload p) {
        double r = 0.0;
        std::vector<std::uint64_t> c;
        decode_outcome<std::uint64_t>(p, r, c);
    });
    // A result of 2^64-1 bytes; 2^61 children in no bytes.
    std::vector<std::uint64_t> c;
    EXPECT_THROW(decode_outcome<std::uint64_t>(u64s({kMax}), result, c), ProtocolError);
    EXPECT_THROW(decode_outcome<std::uint64_t>(with_byte(u64s({8, 0, kHuge}), 0), result, c), ProtocolError);
    EXPECT_THROW(decode_outcome<std::uint64_t>(u64s({8, 0, kHuge}), result, c), ProtocolError);
}

}  // namespace

namespace {

// Encodes `results` as the engine does, for item_offsets() to cut.
template <class R>
wq::Bytes encode_all(const std::vector<R>& results) {
    wq::detail::ResultEncoder<R> encoder;
    for (const R& result : results)
        encoder.add(result);
    return encoder.take();
}

// Each cut of a piece decodes, alone, to its own items: what rank 0 delivers of a piece that
// overlaps items another copy brought first (Options::reissue).
template <class R>
void expect_cuts_decode(const std::vector<R>& results) {
    const wq::Bytes bytes = encode_all(results);
    const auto offsets =
        wq::detail::item_offsets(wq::detail::result_encoding_of<R>().layout, bytes, results.size());
    ASSERT_TRUE(offsets.has_value()) << wq::detail::encoding_name<R>();
    ASSERT_EQ(offsets->size(), results.size() + 1);
    EXPECT_EQ(offsets->front(), 0U);
    EXPECT_EQ(offsets->back(), bytes.size());
    for (std::size_t k = 0; k < results.size(); ++k) {
        const std::span<const std::byte> one =
            std::span<const std::byte>(bytes).subspan((*offsets)[k], (*offsets)[k + 1] - (*offsets)[k]);
        std::size_t seen = 0;
        wq::detail::decode_results<R>(one, 1, [&](std::size_t, R&& result) {
            EXPECT_EQ(result, results[k]) << "item " << k;
            ++seen;
        });
        EXPECT_EQ(seen, 1U);
    }
}

TEST(ResultEncodingTest, pieces_of_every_encoding_are_cut_at_their_items) {
    expect_cuts_decode<double>({1.5, -2.0, 3.25});
    expect_cuts_decode<std::vector<double>>({{1.0, 2.0}, {}, {3.0, 4.0, 5.0}});
    expect_cuts_decode<std::vector<std::uint8_t>>({{1}, {2, 3, 4}, {}});
    expect_cuts_decode<std::string>({"a", "", "longer than one word"});  // a Boost archive each
}

TEST(ResultEncodingTest, bytes_that_do_not_divide_into_the_items_are_not_cut) {
    using wq::detail::item_offsets;
    using wq::detail::ResultLayout;
    const wq::Bytes doubles = encode_all<double>({1.0, 2.0, 3.0});
    EXPECT_FALSE(item_offsets(ResultLayout{sizeof(double), 0}, doubles, 2));  // 24 bytes are 3 items
    EXPECT_FALSE(item_offsets(ResultLayout{}, doubles, 3));                   // a name alone: no layout
    const wq::Bytes vectors = encode_all<std::vector<double>>({{1.0}, {2.0, 3.0}});
    const ResultLayout by_double{0, sizeof(double)};
    EXPECT_TRUE(item_offsets(by_double, vectors, 2));
    EXPECT_FALSE(item_offsets(by_double, vectors, 1));  // bytes left over
    EXPECT_FALSE(item_offsets(by_double, vectors, 3));  // runs out
    // A length that claims more than the bytes hold, and a count beyond any the bytes could hold.
    wq::Bytes lying = vectors;
    const std::uint64_t huge = std::numeric_limits<std::uint64_t>::max() / 4;
    std::memcpy(lying.data(), &huge, sizeof huge);
    EXPECT_FALSE(item_offsets(by_double, lying, 2));
    EXPECT_FALSE(item_offsets(by_double, vectors, std::numeric_limits<std::size_t>::max()));
    // No items, no bytes: cut trivially.
    EXPECT_TRUE(item_offsets(by_double, {}, 0));
}

}  // namespace
