// The encoders and decoders of messages.hpp.

#include "messages.hpp"

#include <limits>
#include <string>

#include <wq/error.hpp>

namespace wq::detail {
namespace {

Writer& put_range(Writer& writer, Range range) {
    return writer.put<std::uint64_t>(range.first).put<std::uint64_t>(range.count);
}

Range get_range(Reader& reader) {
    Range range;
    range.first = reader.get<std::uint64_t>();
    range.count = reader.get<std::uint64_t>();
    if (range.count > std::numeric_limits<std::size_t>::max() - range.first)
        throw ProtocolError("a libwq message holds a range that wraps around");
    return range;
}

// An array of trivially copyable values: u64 count, then the values' bytes.
template <class T>
void put_array(Writer& writer, const std::vector<T>& values) {
    writer.put<std::uint64_t>(values.size());
    writer.put_bytes(std::as_bytes(std::span(values)));
}

template <class T>
std::vector<T> get_array(Reader& reader) {
    const auto count = reader.get<std::uint64_t>();
    if (count > reader.rest().size() / sizeof(T))
        throw ProtocolError("a libwq message is shorter than the array it announces");
    std::vector<T> values;
    values.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i)
        values.push_back(reader.get<T>());
    return values;
}

// A count that the rest of the message must be able to hold, at `least` bytes per entry.
std::uint64_t get_count(Reader& reader, std::size_t least) {
    const auto count = reader.get<std::uint64_t>();
    if (count > reader.rest().size() / least)
        throw ProtocolError("a libwq message is shorter than the list it announces");
    return count;
}

}  // namespace

std::string tag_name(int tag) {
    switch (static_cast<Tag>(tag)) {
        case Tag::hello:
            return "hello";
        case Tag::go:
            return "go";
        case Tag::config_error:
            return "config_error";
        case Tag::result:
            return "result";
        case Tag::done:
            return "done";
        case Tag::error:
            return "error";
        case Tag::abort:
            return "abort";
        case Tag::bye:
            return "bye";
        case Tag::failed:
            return "failed";
        case Tag::retry:
            return "retry";
        case Tag::retry_result:
            return "retry_result";
        case Tag::retry_done:
            return "retry_done";
        case Tag::relayed:
            return "relayed";
        case Tag::idle:
            return "idle";
        case Tag::reissue:
            return "reissue";
        case Tag::reissue_done:
            return "reissue_done";
        case Tag::drop:
            return "drop";
        case Tag::over:
            return "over";
        case Tag::left_behind_bye:
            return "left_behind_bye";
        case Tag::gone:
            return "gone";
        case Tag::shared:
            return "shared";
        case Tag::shared_failure:
            return "shared_failure";
        case Tag::mw_request:
            return "mw_request";
        case Tag::mw_chunk:
            return "mw_chunk";
        case Tag::mw_batch_ask:
            return "mw_batch_ask";
        case Tag::mw_batch:
            return "mw_batch";
        case Tag::mw_group_ask:
            return "mw_group_ask";
        case Tag::mw_group_chunk:
            return "mw_group_chunk";
        case Tag::mw_group_leave:
            return "mw_group_leave";
        case Tag::mw_group_start:
            return "mw_group_start";
        case Tag::ws_ready:
            return "ws_ready";
        case Tag::ws_start:
            return "ws_start";
        case Tag::ws_steal_request:
            return "ws_steal_request";
        case Tag::ws_steal_reply:
            return "ws_steal_reply";
        case Tag::ws_terminate:
            return "ws_terminate";
        case Tag::ws_quiet:
            return "ws_quiet";
        case Tag::ws_release:
            return "ws_release";
        case Tag::ad_release:
            return "ad_release";
        case Tag::ad_released:
            return "ad_released";
        case Tag::ad_items:
            return "ad_items";
        case Tag::ad_stop:
            return "ad_stop";
    }
    return "tag " + std::to_string(tag);
}

Bytes Hello::encode() const {
    Writer writer;
    writer.put_string(problem);
    writer.put<std::uint64_t>(settings.size());
    for (const auto& s : settings)
        writer.put_string(s.key).put_string(s.value);
    return std::move(writer).take();
}

Hello Hello::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    Hello hello{reader.get_string(), {}};
    const auto count = get_count(reader, 2 * sizeof(std::uint64_t));
    for (std::uint64_t i = 0; i < count; ++i) {
        Setting s;
        s.key = reader.get_string();
        s.value = reader.get_string();
        hello.settings.push_back(std::move(s));
    }
    reader.expect_end();
    return hello;
}

Bytes ConfigProblem::encode() const {
    Writer writer;
    writer.put_string(text);
    return std::move(writer).take();
}

ConfigProblem ConfigProblem::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    ConfigProblem problem{reader.get_string()};
    reader.expect_end();
    return problem;
}

Bytes ResultPiece::encode(Range range, std::span<const std::byte> note, Bytes results) {
    Writer writer(std::move(results));
    writer.put_bytes(note);
    put_range(writer, range).put<std::uint64_t>(note.size());
    return std::move(writer).take();
}

ResultPiece ResultPiece::decode(std::span<const std::byte> payload) {
    constexpr std::size_t trailer_size = 3 * sizeof(std::uint64_t);
    if (payload.size() < trailer_size)
        throw ProtocolError("a libwq result message is shorter than its trailer");
    Reader trailer(payload.subspan(payload.size() - trailer_size));
    ResultPiece piece;
    piece.range = get_range(trailer);
    const auto note_size = trailer.get<std::uint64_t>();
    if (note_size > payload.size() - trailer_size)
        throw ProtocolError("a libwq result message is shorter than its note");
    const std::size_t results_size = payload.size() - trailer_size - note_size;
    piece.results = payload.first(results_size);
    piece.note = payload.subspan(results_size, note_size);
    return piece;
}

Bytes Done::encode() const {
    Writer writer;
    const RankStats& s = stats;
    writer.put(s.rank).put<std::uint64_t>(s.items).put<std::uint64_t>(s.chunks).put(s.busy_s).put(s.idle_s);
    writer.put(s.messages)
        .put(s.result_bytes)
        .put(s.largest_message_bytes)
        .put(s.peak_rss_bytes)
        .put(s.wall_s)
        .put(s.cpu_s);
    put_array(writer, events);
    put_array(writer, costs);
    return std::move(writer).take();
}

Done Done::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    Done done;
    RankStats& s = done.stats;
    s.rank = reader.get<int>();
    s.items = reader.get<std::uint64_t>();
    s.chunks = reader.get<std::uint64_t>();
    s.busy_s = reader.get<double>();
    s.idle_s = reader.get<double>();
    s.messages = reader.get<std::uint64_t>();
    s.result_bytes = reader.get<std::uint64_t>();
    s.largest_message_bytes = reader.get<std::uint64_t>();
    s.peak_rss_bytes = reader.get<std::uint64_t>();
    s.wall_s = reader.get<double>();
    s.cpu_s = reader.get<double>();
    done.events = get_array<TraceEvent>(reader);
    done.costs = get_array<MeasuredCost>(reader);
    reader.expect_end();
    // The events came as raw bytes: a kind beyond the enumeration would be written to the trace
    // as whatever trace_kind_name() makes of it, and a range that wraps as no range at all.
    for (const TraceEvent& event : done.events) {
        if (event.kind > TraceKind::duplicate)
            throw ProtocolError("a done message holds a trace event of unknown kind " +
                                std::to_string(static_cast<int>(event.kind)));
        if (event.count > std::numeric_limits<std::uint64_t>::max() - event.first)
            throw ProtocolError("a done message holds a trace event whose range wraps around");
    }
    return done;
}

Bytes Failure::encode() const {
    Writer writer;
    writer.put(origin).put_string(text);
    return std::move(writer).take();
}

Failure Failure::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    Failure failure;
    failure.origin = reader.get<int>();
    failure.text = reader.get_string();
    reader.expect_end();
    return failure;
}

// A failed or retry message names one item of its non-empty unit.
static void check_item_in_unit(Range unit, std::size_t item, const char* message) {
    if (unit.empty() || item < unit.first || item >= unit.end())
        throw ProtocolError(std::string("a ") + message + " message whose item is not among its items");
}

Bytes ItemFailed::encode() const {
    Writer writer;
    put_range(writer, unit).put<std::uint64_t>(item).put<std::uint8_t>(from_retry ? 1 : 0).put_string(text);
    return std::move(writer).take();
}

ItemFailed ItemFailed::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    ItemFailed failed;
    failed.unit = get_range(reader);
    failed.item = reader.get<std::uint64_t>();
    const auto flag = reader.get<std::uint8_t>();
    if (flag > 1)
        throw ProtocolError("a failed message with a malformed flag");
    failed.from_retry = flag == 1;
    failed.text = reader.get_string();
    reader.expect_end();
    check_item_in_unit(failed.unit, failed.item, "failed");
    return failed;
}

Bytes RetryDone::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(items_after_done).put(busy_s_after_done).put<std::uint64_t>(result_bytes_after_done);
    put_array(writer, costs);
    return std::move(writer).take();
}

RetryDone RetryDone::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    RetryDone done;
    done.items_after_done = reader.get<std::uint64_t>();
    done.busy_s_after_done = reader.get<double>();
    done.result_bytes_after_done = reader.get<std::uint64_t>();
    done.costs = get_array<MeasuredCost>(reader);
    for (const MeasuredCost& cost : done.costs) {
        if (!(cost.seconds >= 0.0))
            throw ProtocolError("a retry's answer holds a negative or undefined cost");
    }
    reader.expect_end();
    return done;
}

Bytes RetryAsk::encode() const {
    Writer writer;
    put_range(writer, unit).put<std::uint64_t>(item);
    return std::move(writer).take();
}

RetryAsk RetryAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    RetryAsk ask;
    ask.unit = get_range(reader);
    ask.item = reader.get<std::uint64_t>();
    reader.expect_end();
    check_item_in_unit(ask.unit, ask.item, "retry");
    return ask;
}

Bytes CopyAsk::encode() const {
    Writer writer;
    put_range(writer, span).put<std::uint64_t>(skip.size());
    for (const Range& range : skip)
        put_range(writer, range);
    return std::move(writer).take();
}

CopyAsk CopyAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    CopyAsk ask;
    ask.span = get_range(reader);
    const auto count = get_count(reader, 2 * sizeof(std::uint64_t));
    ask.skip.reserve(count);
    std::size_t after = ask.span.first;
    for (std::uint64_t i = 0; i < count; ++i) {
        const Range range = get_range(reader);
        if (range.empty() || range.first < after || range.end() > ask.span.end())
            throw ProtocolError("a copy's skipped items are not in order inside its span");
        after = range.end();
        ask.skip.push_back(range);
    }
    reader.expect_end();
    if (ask.span.empty())
        throw ProtocolError("a copy of no items");
    return ask;
}

Bytes ChunkAsk::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(last.items).put(last.busy_s).put(last.sum_sq_item_s);
    return std::move(writer).take();
}

ChunkAsk ChunkAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    ChunkAsk ask;
    ask.last.items = reader.get<std::uint64_t>();
    ask.last.busy_s = reader.get<double>();
    ask.last.sum_sq_item_s = reader.get<double>();
    reader.expect_end();
    return ask;
}

Bytes ChunkGrant::encode() const {
    Writer writer;
    put_range(writer, range);
    return std::move(writer).take();
}

ChunkGrant ChunkGrant::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    ChunkGrant grant{get_range(reader)};
    reader.expect_end();
    return grant;
}

namespace {

void put_timing(Writer& writer, const ChunkTiming& timing) {
    writer.put<std::uint64_t>(timing.items).put(timing.busy_s).put(timing.sum_sq_item_s);
}

ChunkTiming get_timing(Reader& reader) {
    ChunkTiming timing;
    timing.items = reader.get<std::uint64_t>();
    timing.busy_s = reader.get<double>();
    timing.sum_sq_item_s = reader.get<double>();
    return timing;
}

}  // namespace

Bytes BatchAsk::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(members.size());
    for (const MemberTiming& member : members) {
        writer.put<std::int32_t>(member.worker);
        put_timing(writer, member.total);
    }
    return std::move(writer).take();
}

BatchAsk BatchAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    BatchAsk ask;
    const auto count = get_count(reader, sizeof(std::int32_t) + 3 * sizeof(std::uint64_t));
    ask.members.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) {
        MemberTiming member;
        member.worker = reader.get<std::int32_t>();
        member.total = get_timing(reader);
        ask.members.push_back(member);
    }
    reader.expect_end();
    return ask;
}

Bytes GroupAsk::encode() const {
    Writer writer;
    writer.put<std::uint8_t>(after_chunk ? 1 : 0);
    put_timing(writer, last);
    return std::move(writer).take();
}

GroupAsk GroupAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    GroupAsk ask;
    const auto flag = reader.get<std::uint8_t>();
    if (flag > 1)
        throw ProtocolError("a group ask's flag is neither 0 nor 1");
    ask.after_chunk = flag == 1;
    ask.last = get_timing(reader);
    reader.expect_end();
    return ask;
}

Bytes StealReply::encode() const {
    Writer writer;
    put_range(writer, stolen).put<std::uint64_t>(kept);
    return std::move(writer).take();
}

StealReply StealReply::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    StealReply reply;
    reply.stolen = get_range(reader);
    reply.kept = reader.get<std::uint64_t>();
    reader.expect_end();
    return reply;
}

Bytes ReleaseAsk::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(count);
    return std::move(writer).take();
}

ReleaseAsk ReleaseAsk::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    ReleaseAsk ask{reader.get<std::uint64_t>()};
    reader.expect_end();
    return ask;
}

Bytes RelayBundle::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(entries.size());
    for (const Entry& entry : entries) {
        writer.put<std::int32_t>(entry.source).put<std::int32_t>(entry.tag);
        writer.put<std::uint64_t>(entry.payload.size()).put_bytes(entry.payload);
    }
    return std::move(writer).take();
}

RelayBundle RelayBundle::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    RelayBundle bundle;
    const auto count = get_count(reader, 2 * sizeof(std::int32_t) + sizeof(std::uint64_t));
    bundle.entries.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) {
        Entry entry;
        entry.source = reader.get<std::int32_t>();
        entry.tag = reader.get<std::int32_t>();
        const auto size = reader.get<std::uint64_t>();
        if (size > reader.rest().size())
            throw ProtocolError("a libwq message is shorter than the relayed message it announces");
        const std::span<const std::byte> bytes = reader.rest().first(size);
        entry.payload.assign(bytes.begin(), bytes.end());
        (void)reader.skip(size);
        bundle.entries.push_back(std::move(entry));
    }
    reader.expect_end();
    return bundle;
}

Bytes Bye::encode() const {
    Writer writer;
    put_array(writer, sent);
    return std::move(writer).take();
}

Bye Bye::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    Bye bye;
    bye.sent = get_array<std::uint64_t>(reader);
    reader.expect_end();
    return bye;
}

Bytes RangeList::encode() const {
    Writer writer;
    writer.put<std::uint64_t>(ranges.size());
    for (const Range& range : ranges)
        put_range(writer, range);
    return std::move(writer).take();
}

RangeList RangeList::decode(std::span<const std::byte> payload) {
    Reader reader(payload);
    RangeList list;
    const auto count = get_count(reader, 2 * sizeof(std::uint64_t));
    list.ranges.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i)
        list.ranges.push_back(get_range(reader));
    reader.expect_end();
    return list;
}

}  // namespace wq::detail
