// libFuzzer target: chunk-policy specifications. Input: byte 0 picks the worker count (1..64),
// bytes 1-2 the items (0..65535), the rest is the specification. make_chunk_policy() may only throw
// wq::ConfigError; a policy it makes is then run over the items, as the master would run it, and
// must neither crash nor hit undefined behaviour whatever its parameters.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 3)
        return 0;
    const int workers = 1 + data[0] % 64;
    const std::size_t items = data[1] | (std::size_t{data[2]} << 8);
    const std::string_view spec(reinterpret_cast<const char*>(data + 3), size - 3);
    std::unique_ptr<wq::ChunkPolicy> policy;
    try {
        policy = wq::make_chunk_policy(spec, workers);
    } catch (const wq::ConfigError&) {
        return 0;
    }
    (void)policy->name();
    // Hand out every item, round robin, reporting each chunk as computed at a rate that differs per
    // worker (the adaptive policies divide by measured times). A chunk of 0 would never end the loop.
    std::size_t remaining = items;
    for (int k = 0; remaining > 0; ++k) {
        const int worker = k % workers;
        const std::size_t chunk = policy->next(wq::ChunkRequest{items, remaining, workers, worker});
        if (chunk == 0)
            break;
        const std::size_t taken = std::min(chunk, remaining);
        remaining -= taken;
        const double item_s = 1e-3 * (1 + worker);
        policy->record(wq::ChunkReport{worker, taken, item_s * static_cast<double>(taken),
                                       item_s * item_s * static_cast<double>(taken)});
    }
    return 0;
}
