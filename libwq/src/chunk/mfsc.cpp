#include <cassert>
#include <cmath>

#include <wq/chunk/mfsc.hpp>

namespace wq::chunk {

std::size_t mfsc_chunk(std::size_t total_items, int workers) noexcept {
    assert(workers >= 1);
    const std::size_t fair_share = ceil_div(total_items, worker_count(workers));
    if (fair_share <= 2) {
        return 1 + (fair_share == 2 ? 1 : 0);  // T = 2: 2 ln 2 / ln 2; T <= 1: one item
    }
    const auto t = static_cast<double>(fair_share);
    const double k = std::floor(t * std::log(2.0) / std::log(t) + 0.5);
    // T ln 2 / ln T < T for T > 2, so k fits; the clamp guards against rounding at the edges.
    if (!(k >= 1.0)) {
        return 1;
    }
    if (!(k < t)) {
        return fair_share;
    }
    return static_cast<std::size_t>(k);
}

std::size_t MfscPolicy::next(const ChunkRequest& request) {
    assert(valid_request(request));
    return clamp_chunk(mfsc_chunk(request.total_items, request.workers), request.remaining_items);
}

}  // namespace wq::chunk
