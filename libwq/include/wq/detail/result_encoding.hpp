#pragma once
/// @file
/// Internal: what the engine knows of a run's encoded results without their type. Its name goes into
/// a resume journal's identity; its layout lets rank 0 cut a piece of results at item boundaries, so
/// that with Options::reissue a piece that overlaps items another copy brought first keeps the items
/// no copy brought (a piece that cannot be cut is dropped whole, and its other items wait for
/// another round of copies).

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace wq::detail {

/// How a piece's bytes divide into its items' results.
struct ResultLayout {
    /// Every item's result is this many bytes (raw results, a wq::Loop's fixed item size); 0: not so.
    std::size_t fixed_bytes = 0;
    /// Every item's result is a 64-bit length, then that many units of this many bytes (raw vectors:
    /// the element's size; Boost archives: 1); 0: not so.
    std::size_t length_unit = 0;
};

/// The results' type and encoding: `name` for the journal's identity, `layout` for cutting pieces.
struct ResultEncoding {
    /// A name alone: the pieces cannot be cut (for_each's empty results, programs' own encodings).
    // NOLINTNEXTLINE(google-explicit-constructor): a name converts, as the engine took names before
    ResultEncoding(std::string_view encoding_name) : name(encoding_name) {}
    // NOLINTNEXTLINE(google-explicit-constructor): and so does a literal
    ResultEncoding(const char* encoding_name) : name(encoding_name) {}
    ResultEncoding(std::string_view encoding_name, ResultLayout how) : name(encoding_name), layout(how) {}

    std::string name;
    ResultLayout layout;
};

/// The offsets at which the `count` items of `bytes` start, and its end (count + 1 entries), or
/// nothing if `layout` cannot tell them or the bytes do not divide into `count` items that way.
[[nodiscard]] std::optional<std::vector<std::size_t>> item_offsets(const ResultLayout& layout,
                                                                   std::span<const std::byte> bytes,
                                                                   std::size_t count);

}  // namespace wq::detail
