// libFuzzer target: the resume journal's reader. Byte 0 picks how the rest is read:
//   even: the rest is the journal file itself;
//   odd:  the rest describes records (u16 first item, u8 item count, u8 byte count, the bytes), which
//         the target writes as a journal with valid checksums, then flips the byte at the offset
//         given by the input's last two bytes. Checksums stop random bytes at once; this reaches the
//         checks behind them (items out of range, overlapping records, torn records).
// parse_journal() may only throw wq::ConfigError (not a journal, or another run's).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#define XXH_INLINE_ALL
#include <xxhash.h>

#include <wq/error.hpp>

#include "core/journal.hpp"

namespace {

const wq::detail::JournalIdentity kIdentity{1000, "fuzz", "raw of double (8 bytes)"};

void put_u64(wq::Bytes& out, std::uint64_t value) {
    const auto* begin = reinterpret_cast<const std::byte*>(&value);
    out.insert(out.end(), begin, begin + sizeof value);
}

void put_text(wq::Bytes& out, const char* text, std::size_t size) {
    const auto* begin = reinterpret_cast<const std::byte*>(text);
    out.insert(out.end(), begin, begin + size);
}

// The format of journal.hpp, written here independently of JournalWriter (which needs a file).
wq::Bytes journal_of(const std::uint8_t* data, std::size_t size) {
    wq::Bytes file;
    const std::string identity = kIdentity.fingerprint + "\n" + kIdentity.encoding;
    put_text(file, "WQJRNL01", 8);
    put_u64(file, kIdentity.items);
    put_u64(file, identity.size());
    put_text(file, identity.data(), identity.size());
    put_u64(file, XXH64(file.data(), file.size(), 0));
    std::size_t at = 0;
    while (size - at >= 4) {
        const std::uint64_t first = data[at] | (std::uint64_t{data[at + 1]} << 8);
        const std::uint64_t count = data[at + 2];
        const std::size_t bytes = std::min<std::size_t>(data[at + 3], size - at - 4);
        at += 4;
        const std::size_t start = file.size();
        put_text(file, "WQREC001", 8);
        put_u64(file, first);
        put_u64(file, count);
        put_u64(file, bytes);
        put_text(file, reinterpret_cast<const char*>(data + at), bytes);
        at += bytes;
        put_u64(file, XXH64(file.data() + start, file.size() - start, 0));
    }
    if (size >= 2) {
        const std::size_t flip = (data[size - 2] | (std::size_t{data[size - 1]} << 8));
        if (flip < file.size())
            file[flip] ^= std::byte{0x5a};
    }
    return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0)
        return 0;
    try {
        if (data[0] % 2 == 0) {
            (void)wq::detail::parse_journal(
                std::span<const std::byte>(reinterpret_cast<const std::byte*>(data) + 1, size - 1),
                "fuzz.wqj", kIdentity);
        } else {
            (void)wq::detail::parse_journal(journal_of(data + 1, size - 1), "fuzz.wqj", kIdentity);
        }
    } catch (const wq::ConfigError&) {
        // Not a journal, or one of another run.
    }
    return 0;
}
