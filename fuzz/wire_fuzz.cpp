// libFuzzer target: every decoder of a wire message. Byte 0 picks the decoder, the rest is its
// payload (for the result codec and wq::expand, a u64 item count comes first). A decoder may only
// throw wq::ProtocolError; whatever it returns is then used the way its receiver uses it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include <wq/detail/codec.hpp>
#include <wq/error.hpp>
#include <wq/expand.hpp>

#include "core/item_map.hpp"
#include "core/messages.hpp"

namespace {

using wq::detail::decode_results;

// The u64 at the front of `bytes` (0 if there is none), removed from it.
std::uint64_t take_count(std::span<const std::byte>& bytes) {
    std::uint64_t count = 0;
    if (bytes.size() >= sizeof count) {
        std::memcpy(&count, bytes.data(), sizeof count);
        bytes = bytes.subspan(sizeof count);
    }
    return count;
}

template <class R>
void decode_counted(std::span<const std::byte> bytes) {
    const std::uint64_t count = take_count(bytes);
    std::size_t taken = 0;
    decode_results<R>(bytes, count, [&](std::size_t, R&&) { ++taken; });
}

// A resumed run's go: the item map made of it, then every run item sent through it and back.
void decode_go(std::span<const std::byte> bytes) {
    const std::uint64_t items = take_count(bytes);
    const auto map = wq::detail::item_map_of(wq::detail::RangeList::decode(bytes).ranges, items);
    if (map.size() == 0)
        return;
    map.split(wq::Range{0, map.size()}, [&](wq::Range run, wq::Range caller) {
        (void)map.to_caller(run);
        (void)map.to_run(caller);
        (void)map.caller_item(run.first);
    });
}

void decode(std::uint8_t which, std::span<const std::byte> payload) {
    using namespace wq::detail;
    switch (which) {
        case 0:
            (void)Hello::decode(payload);
            return;
        case 1:
            (void)ConfigProblem::decode(payload);
            return;
        case 2: {
            // The coordinator decodes a piece's results for the items of its range.
            const ResultPiece piece = ResultPiece::decode(payload);
            decode_results<double>(piece.results, piece.range.count, [](std::size_t, double&&) {});
            return;
        }
        case 3:
            (void)Done::decode(payload);
            return;
        case 4:
            (void)Failure::decode(payload);
            return;
        case 5:
            (void)ItemFailed::decode(payload);
            return;
        case 6:
            (void)RetryAsk::decode(payload);
            return;
        case 7:
            (void)ChunkAsk::decode(payload);
            return;
        case 8:
            (void)ChunkGrant::decode(payload);
            return;
        case 9:
            (void)StealReply::decode(payload);
            return;
        case 10:
            (void)ReleaseAsk::decode(payload);
            return;
        case 11:
            (void)RangeList::decode(payload);
            return;
        case 12:
            decode_go(payload);
            return;
        // The result codec, one case per encoding: raw, raw vectors, Boost archive.
        case 13:
            decode_counted<double>(payload);
            return;
        case 14:
            decode_counted<std::vector<float>>(payload);
            return;
        case 15:
            decode_counted<std::string>(payload);
            return;
        case 16:
            decode_counted<std::vector<std::string>>(payload);
            return;
        // wq::expand: a generation of tasks as rank 0 shares it, a task's outcome.
        case 17:
            (void)decode_tasks<std::uint64_t>(payload);
            return;
        case 18:
            (void)decode_tasks<std::vector<int>>(payload);
            return;
        case 19: {
            double result = 0.0;
            std::vector<std::uint64_t> children;
            decode_outcome<std::uint64_t>(payload, result, children);
            return;
        }
        case 20: {
            std::string result;
            std::vector<std::vector<int>> children;
            decode_outcome<std::vector<int>>(payload, result, children);
            return;
        }
        // master_worker in groups.
        case 21:
            (void)BatchAsk::decode(payload);
            return;
        case 22:
            (void)GroupAsk::decode(payload);
            return;
        // A group leader's bundle of other ranks' messages, each decoded as the coordinator would.
        case 23:
            for (const auto& entry : wq::detail::RelayBundle::decode(payload).entries) {
                if (entry.tag == wq::detail::tag_value(wq::detail::Tag::hello) && !entry.payload.empty())
                    (void)Hello::decode(entry.payload);
                else if (entry.tag == wq::detail::tag_value(wq::detail::Tag::result))
                    (void)ResultPiece::decode(entry.payload);
                else if (entry.tag == wq::detail::tag_value(wq::detail::Tag::done))
                    (void)Done::decode(entry.payload);
            }
            return;
        // Options::reissue: a copy's span with its skipped items.
        case 24:
            (void)CopyAsk::decode(payload);
            return;
        default:
            return;
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0)
        return 0;
    const auto* bytes = reinterpret_cast<const std::byte*>(data);
    try {
        decode(data[0], std::span<const std::byte>(bytes + 1, size - 1));
    } catch (const wq::ProtocolError&) {
        // A malformed message, refused with one sentence.
    }
    return 0;
}
