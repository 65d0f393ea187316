#pragma once
/// @file
/// Boost's binary input archive, except that no length read from the archive can exceed the
/// archive's own size. Boost's binary_iarchive resizes a string (or a container) to the length the
/// bytes announce before it reads a character, so a corrupt result message of a few bytes could
/// make rank 0 allocate terabytes (found by fuzz/wire_fuzz.cpp). Every character of a string takes
/// a byte of the archive, so a longer string is certainly corrupt; so is a container of more elements
/// than the archive has bytes, unless its elements encode to nothing at all, which no result worth
/// sending does.
///
/// The archive is its own type, so types whose serialization is written for binary_iarchive alone
/// (rather than for any Archive) do not decode through it; every serialize() template does.

#include <cstddef>
#include <istream>
#include <string>
#include <utility>

#include <boost/archive/binary_iarchive_impl.hpp>
#include <boost/archive/detail/register_archive.hpp>
// The member definitions that libboost_serialization compiles for binary_iarchive only.
#include <boost/archive/impl/archive_serializer_map.ipp>
#include <boost/archive/impl/basic_binary_iarchive.ipp>
#include <boost/archive/impl/basic_binary_iprimitive.ipp>
#include <boost/serialization/collection_size_type.hpp>

#include <wq/error.hpp>

namespace wq::detail {

/// A binary input archive (no header) over `size` bytes of `buffer` that throws ProtocolError for
/// a string, or a collection, longer than those bytes, before anything is allocated for it.
class BoundedIarchive
    : public boost::archive::binary_iarchive_impl<BoundedIarchive, char, std::char_traits<char>> {
    using Base = boost::archive::binary_iarchive_impl<BoundedIarchive, char, std::char_traits<char>>;
    friend class boost::archive::detail::interface_iarchive<BoundedIarchive>;
    friend class boost::archive::basic_binary_iarchive<BoundedIarchive>;
    friend class boost::archive::basic_binary_iprimitive<BoundedIarchive, char, std::char_traits<char>>;
    friend class boost::archive::load_access;

public:
    /// Reads from `buffer`, which holds `size` bytes.
    BoundedIarchive(std::streambuf& buffer, std::size_t size)
        : Base(buffer, boost::archive::no_header), _size(size) {}

    // Boost calls these through the most derived archive (CRTP), so they replace its own.
    using Base::load;
    void load(std::string& text) {
        std::size_t length = 0;
        Base::load(length);
        check(length, 1);
        text.resize(length);
        if (length > 0)
            load_binary(text.data(), length);
    }
    void load(std::wstring& text) {
        std::size_t length = 0;
        Base::load(length);
        check(length, sizeof(wchar_t));
        text.resize(length);
        if (length > 0)
            load_binary(text.data(), length * sizeof(wchar_t));
    }
    template <class T>
    void load_override(T& value) {
        Base::load_override(value);
    }
    void load_override(boost::serialization::collection_size_type& count) {
        Base::load_override(count);
        check(std::as_const(count), 1);
    }

private:
    void check(std::size_t count, std::size_t bytes_each) const {
        if (count > _size / bytes_each)
            throw ProtocolError("a result message announces " + std::to_string(count) +
                                " elements in an archive of " + std::to_string(_size) + " bytes");
    }
    std::size_t _size;
};

}  // namespace wq::detail

BOOST_SERIALIZATION_REGISTER_ARCHIVE(wq::detail::BoundedIarchive)
BOOST_SERIALIZATION_USE_ARRAY_OPTIMIZATION(wq::detail::BoundedIarchive)
