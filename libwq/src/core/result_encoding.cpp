#include <cstdint>
#include <cstring>

#include <wq/detail/result_encoding.hpp>

namespace wq::detail {

std::optional<std::vector<std::size_t>> item_offsets(const ResultLayout& layout,
                                                     std::span<const std::byte> bytes, std::size_t count) {
    std::vector<std::size_t> offsets;
    if (layout.fixed_bytes > 0) {
        if (bytes.size() / layout.fixed_bytes != count || bytes.size() % layout.fixed_bytes != 0)
            return std::nullopt;
        offsets.reserve(count + 1);
        for (std::size_t k = 0; k <= count; ++k)
            offsets.push_back(k * layout.fixed_bytes);
        return offsets;
    }
    if (layout.length_unit == 0)
        return std::nullopt;
    // Bounded by the bytes: a hostile count cannot make this reserve more than the message holds.
    if (count > bytes.size() / sizeof(std::uint64_t))
        return std::nullopt;
    offsets.reserve(count + 1);
    std::size_t at = 0;
    for (std::size_t k = 0; k < count; ++k) {
        offsets.push_back(at);
        std::uint64_t length = 0;
        if (bytes.size() - at < sizeof length)
            return std::nullopt;
        std::memcpy(&length, bytes.data() + at, sizeof length);
        at += sizeof length;
        if (length > (bytes.size() - at) / layout.length_unit)
            return std::nullopt;
        at += static_cast<std::size_t>(length) * layout.length_unit;
    }
    if (at != bytes.size())
        return std::nullopt;
    offsets.push_back(at);
    return offsets;
}

}  // namespace wq::detail
