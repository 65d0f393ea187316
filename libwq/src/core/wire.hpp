#pragma once
// Internal: packing libwq's own small messages (ranges, counters, texts) into bytes, for
// messages.hpp. Both ends run the same binary on the same kind of machine, so values travel in
// native byte order. A Reader checks every size and throws ProtocolError on a short message.

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include <wq/error.hpp>
#include <wq/transport.hpp>

namespace wq::detail {

/// Appends trivially copyable values and strings to a byte buffer.
class Writer {
public:
    Writer() = default;
    /// Appends to `bytes` (a message that begins with bytes made elsewhere, such as results).
    explicit Writer(Bytes bytes) : _bytes(std::move(bytes)) {}

    template <class T>
    requires std::is_trivially_copyable_v<T> Writer& put(const T& value) {
        const auto* begin = reinterpret_cast<const std::byte*>(&value);
        _bytes.insert(_bytes.end(), begin, begin + sizeof(T));
        return *this;
    }
    Writer& put_string(std::string_view text) {
        put<std::uint64_t>(text.size());
        const auto* begin = reinterpret_cast<const std::byte*>(text.data());
        _bytes.insert(_bytes.end(), begin, begin + text.size());
        return *this;
    }
    Writer& put_bytes(std::span<const std::byte> bytes) {
        _bytes.insert(_bytes.end(), bytes.begin(), bytes.end());
        return *this;
    }
    [[nodiscard]] Bytes take() && { return std::move(_bytes); }

private:
    Bytes _bytes;
};

/// Reads back what a Writer wrote, in the same order; a short message is a ProtocolError.
class Reader {
public:
    explicit Reader(std::span<const std::byte> bytes) : _bytes(bytes) {}

    template <class T>
    requires std::is_trivially_copyable_v<T> T get() {
        need(sizeof(T));
        T value;
        std::memcpy(&value, _bytes.data(), sizeof(T));
        _bytes = _bytes.subspan(sizeof(T));
        return value;
    }
    std::string get_string() {
        const auto length = get<std::uint64_t>();
        need(length);
        std::string text(reinterpret_cast<const char*>(_bytes.data()), length);
        _bytes = _bytes.subspan(length);
        return text;
    }
    /// Skips `count` bytes (read through rest()); returns *this.
    Reader& skip(std::size_t count) {
        need(count);
        _bytes = _bytes.subspan(count);
        return *this;
    }
    /// Whatever has not been read yet.
    [[nodiscard]] std::span<const std::byte> rest() const noexcept { return _bytes; }
    /// Throws ProtocolError unless everything was read: a message longer than its format is as
    /// wrong as a shorter one.
    void expect_end() const {
        if (!_bytes.empty())
            throw ProtocolError("a libwq message is longer than its format");
    }

private:
    void need(std::size_t count) const {
        if (_bytes.size() < count)
            throw ProtocolError("a libwq message is shorter than its format");
    }
    std::span<const std::byte> _bytes;
};

}  // namespace wq::detail
