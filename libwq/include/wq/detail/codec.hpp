#pragma once
/// @file
/// Encoding results for the trip to rank 0, one item at a time, so that a worker knows at every item
/// how many bytes it holds (Options::max_message_bytes). Trivially copyable results, and vectors of
/// them (an image row, a histogram), are copied as raw bytes; anything else goes through
/// Boost.Serialization's binary archive, one archive per item, so any serialisable type works.
///
/// The bytes of n items are the concatenation of each item's encoding:
///   raw:           the value's bytes (sizeof(R));
///   raw_vectors:   u64 element count, then the elements' bytes;
///   boost_archive: u64 archive size, then a binary archive (no header) of the value.

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

#if __has_include(<cxxabi.h>)
#include <cxxabi.h>
#endif

#include <boost/archive/binary_oarchive.hpp>
#include <boost/serialization/vector.hpp>

#include <wq/detail/bounded_iarchive.hpp>
#include <wq/detail/result_encoding.hpp>
#include <wq/error.hpp>
#include <wq/transport.hpp>

namespace wq::detail {

template <class T>
struct is_vector_of_trivial : std::false_type {};
template <class T, class A>
struct is_vector_of_trivial<std::vector<T, A>> : std::bool_constant<std::is_trivially_copyable_v<T>> {};

/// The encoding libwq uses for results of type R.
enum class Encoding { raw, raw_vectors, boost_archive };
template <class R>
inline constexpr Encoding encoding_of = std::is_trivially_copyable_v<R>  ? Encoding::raw
                                        : is_vector_of_trivial<R>::value ? Encoding::raw_vectors
                                                                         : Encoding::boost_archive;

/// The results' type and encoding as text, for a resume journal's identity: a journal written for
/// other results is refused rather than decoded into garbage. (The type's name is the compiler's, so
/// a journal is for programs built alike.)
/// A type's name as the compiler spells it in source (demangled where the ABI allows).
inline std::string type_name(const std::type_info& type) {
#if __has_include(<cxxabi.h>)
    int status = 0;
    char* name = abi::__cxa_demangle(type.name(), nullptr, nullptr, &status);
    if (status == 0 && name != nullptr) {
        std::string text(name);
        std::free(name);  // NOLINT(cppcoreguidelines-no-malloc): __cxa_demangle's buffer is malloc'd
        return text;
    }
#endif
    return type.name();
}

template <class R>
std::string encoding_name() {
    const char* kind = encoding_of<R> == Encoding::raw           ? "raw"
                       : encoding_of<R> == Encoding::raw_vectors ? "raw vectors"
                                                                 : "boost archive";
    return std::string(kind) + " of " + type_name(typeid(R)) + " (" + std::to_string(sizeof(R)) + " bytes)";
}

/// The name (encoding_name()) and, for rank 0 to cut pieces apart at item boundaries, the layout of
/// results of type R as ResultEncoder writes them.
template <class R>
ResultEncoding result_encoding_of() {
    ResultLayout layout;
    if constexpr (encoding_of<R> == Encoding::raw)
        layout.fixed_bytes = sizeof(R);
    else if constexpr (encoding_of<R> == Encoding::raw_vectors)
        layout.length_unit = sizeof(typename R::value_type);
    else
        layout.length_unit = 1;
    return ResultEncoding(encoding_name<R>(), layout);
}

/// The fewest bytes one result of type R encodes to: a bound on how many results a message of n
/// bytes can hold, checked before anything is reserved for them.
template <class R>
inline constexpr std::size_t min_encoded_bytes = encoding_of<R> == Encoding::raw ? sizeof(R)
                                                                                 : sizeof(std::uint64_t);

/// Appends the encodings of results, one at a time.
template <class R>
class ResultEncoder {
public:
    /// Appends `result`'s encoding.
    void add(const R& result) {
        if constexpr (encoding_of<R> == Encoding::raw) {
            append(&result, sizeof(R));
        } else if constexpr (encoding_of<R> == Encoding::raw_vectors) {
            const std::uint64_t length = result.size();
            append(&length, sizeof length);
            append(result.data(), result.size() * sizeof(typename R::value_type));
        } else {
            std::ostringstream stream(std::ios::binary);
            {
                boost::archive::binary_oarchive archive(stream, boost::archive::no_header);
                archive << result;
            }
            const std::string text = std::move(stream).str();
            const std::uint64_t length = text.size();
            append(&length, sizeof length);
            append(text.data(), text.size());
        }
        ++_count;
    }
    /// Makes room for `bytes` in all, so that a piece of known size is encoded without the buffer
    /// growing (and, while it grows, existing twice).
    void reserve(std::size_t bytes) { _bytes.reserve(bytes); }
    /// Bytes encoded so far.
    [[nodiscard]] std::size_t bytes() const noexcept { return _bytes.size(); }
    /// Results encoded so far.
    [[nodiscard]] std::size_t count() const noexcept { return _count; }
    /// The bytes so far; the encoder starts again empty.
    [[nodiscard]] Bytes take() {
        _count = 0;
        return std::exchange(_bytes, Bytes{});
    }

private:
    void append(const void* data, std::size_t size) {
        const auto* begin = static_cast<const std::byte*>(data);
        _bytes.insert(_bytes.end(), begin, begin + size);
    }
    Bytes _bytes;
    std::size_t _count = 0;
};

/// Decodes the results of `count` items and hands each to `take(k, R&&)`, k = 0..count-1. Throws
/// ProtocolError if the bytes are not exactly `count` encodings.
template <class R, class Take>
void decode_results(std::span<const std::byte> bytes, std::size_t count, Take&& take) {
    const auto corrupt = [] {
        return ProtocolError("a result message does not decode to its range");
    };
    const auto get_length = [&] {
        std::uint64_t length = 0;
        if (bytes.size() < sizeof length)
            throw corrupt();
        std::memcpy(&length, bytes.data(), sizeof length);
        bytes = bytes.subspan(sizeof length);
        return length;
    };
    // Division, not count * sizeof(R): a hostile count would wrap the product around to the size.
    if (count > bytes.size() / min_encoded_bytes<R>)
        throw corrupt();
    if constexpr (encoding_of<R> == Encoding::raw) {
        if (bytes.size() != count * sizeof(R))
            throw corrupt();
    }
    for (std::size_t k = 0; k < count; ++k) {
        R result{};
        if constexpr (encoding_of<R> == Encoding::raw) {
            std::memcpy(&result, bytes.data() + k * sizeof(R), sizeof(R));
        } else if constexpr (encoding_of<R> == Encoding::raw_vectors) {
            using T = typename R::value_type;
            const std::uint64_t length = get_length();
            if (bytes.size() / sizeof(T) < length)
                throw corrupt();
            result.resize(length);
            if (length != 0)
                std::memcpy(result.data(), bytes.data(), length * sizeof(T));
            bytes = bytes.subspan(length * sizeof(T));
        } else {
            const std::uint64_t length = get_length();
            if (bytes.size() < length)
                throw corrupt();
            std::istringstream stream(std::string(reinterpret_cast<const char*>(bytes.data()), length),
                                      std::ios::binary);
            try {
                // Not binary_iarchive: it would allocate whatever length the bytes announce.
                BoundedIarchive archive(*stream.rdbuf(), length);
                archive >> result;
            } catch (const boost::archive::archive_exception&) {
                throw corrupt();
            } catch (const std::length_error&) {
                // A length inside the archive (a string's, a container's) beyond what can exist.
                throw corrupt();
            }
            bytes = bytes.subspan(length);
        }
        take(k, std::move(result));
    }
    if constexpr (encoding_of<R> != Encoding::raw) {
        if (!bytes.empty())
            throw corrupt();
    }
}

}  // namespace wq::detail
