#include <cassert>
#include <cmath>

#include <wq/chunk/awf.hpp>
#include <wq/chunk/wf.hpp>

namespace wq::chunk {

AwfRecord awf_add(AwfRecord record, std::size_t items, double busy_s) noexcept {
    assert(items > 0);
    assert(std::isfinite(busy_s) && busy_s >= 0.0);
    ++record.chunks;
    const auto j = static_cast<double>(record.chunks);
    record.weighted_time_s += j * busy_s;
    record.weighted_items += j * static_cast<double>(items);
    return record;
}

double awf_rate(const AwfRecord& record) noexcept {
    // A chunk measured at zero time says nothing about speed; it must not become an infinite rate.
    if (!(record.weighted_time_s > 0.0) || !(record.weighted_items > 0.0)) {
        return 0.0;
    }
    const double rate = record.weighted_items / record.weighted_time_s;
    return std::isfinite(rate) ? rate : 0.0;
}

std::vector<double> awf_weights(std::span<const double> rates) {
    const auto known = [](double rate) {
        return std::isfinite(rate) && rate > 0.0;
    };
    double known_sum = 0.0;
    std::size_t known_count = 0;
    for (const double rate : rates) {
        if (known(rate)) {
            known_sum += rate;
            ++known_count;
        }
    }
    std::vector<double> weights(rates.size(), 1.0);
    if (known_count == 0 || !std::isfinite(known_sum)) {
        return weights;
    }
    // An unknown worker counts at the mean known rate, so the total is P times that mean and the
    // unknown worker's weight is exactly 1.
    const double mean = known_sum / static_cast<double>(known_count);
    for (std::size_t i = 0; i < rates.size(); ++i) {
        if (known(rates[i])) {
            weights[i] = rates[i] / mean;
        }
    }
    return weights;
}

double awf_chunk_time_s(AwfVariant variant, const ChunkReport& report) noexcept {
    const bool elapsed = variant == AwfVariant::batch_elapsed || variant == AwfVariant::chunk_elapsed;
    if (elapsed && std::isfinite(report.elapsed_s) && report.elapsed_s > report.busy_s) {
        return report.elapsed_s;
    }
    return report.busy_s;
}

AwfPolicy::AwfPolicy(AwfVariant variant, int workers)
    : _variant(variant), _records(worker_count(workers)), _weights(worker_count(workers), 1.0) {}

void AwfPolicy::update_weights() {
    std::vector<double> rates(_records.size());
    for (std::size_t i = 0; i < _records.size(); ++i) {
        rates[i] = awf_rate(_records[i]);
    }
    _weights = awf_weights(rates);
}

std::size_t AwfPolicy::next(const ChunkRequest& request) {
    assert(valid_request(request));
    assert(static_cast<std::size_t>(request.workers) == _records.size());
    if (request.remaining_items == request.total_items) {
        _records.assign(_records.size(), AwfRecord{});
        _weights.assign(_weights.size(), 1.0);
        _batches.reset();
    }
    std::size_t base = request.remaining_items;
    if (_variant == AwfVariant::batch || _variant == AwfVariant::batch_elapsed) {
        const FactoringBatches::Step step = _batches.take(request.remaining_items, request.workers);
        if (step.batch_started) {
            update_weights();
        }
        base = step.batch_remaining;
    } else {
        update_weights();
    }
    const double weight = _weights[static_cast<std::size_t>(request.worker)];
    return clamp_chunk(wf_chunk(weight, base, request.workers), request.remaining_items);
}

void AwfPolicy::record(const ChunkReport& report) {
    assert(valid_report(report, static_cast<int>(_records.size())));
    // Where assertions are off, a malformed report is dropped rather than poisoning the weights.
    if (!valid_report(report, static_cast<int>(_records.size()))) {
        return;
    }
    auto& slot = _records[static_cast<std::size_t>(report.worker)];
    slot = awf_add(slot, report.items, awf_chunk_time_s(_variant, report));
}

std::string AwfPolicy::name() const {
    switch (_variant) {
        case AwfVariant::batch:
            return "awf-b";
        case AwfVariant::chunk:
            return "awf-c";
        case AwfVariant::batch_elapsed:
            return "awf-d";
        case AwfVariant::chunk_elapsed:
            return "awf-e";
    }
    return "awf-c";  // unreachable: every variant is named above
}

}  // namespace wq::chunk
