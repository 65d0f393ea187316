#include <cassert>
#include <cmath>

#include <wq/chunk/awf_time_step.hpp>
#include <wq/chunk/wf.hpp>
#include <wq/loop_history.hpp>

namespace wq::chunk {

namespace {

// Sizes every per-worker vector of `history` for `workers`, dropping what a different P left.
void fit(AwfTimeSteps& history, std::size_t workers) {
    if (history.records.size() == workers && history.step_time_s.size() == workers &&
        history.step_items.size() == workers) {
        return;
    }
    history = AwfTimeSteps{};
    history.records.resize(workers);
    history.step_time_s.assign(workers, 0.0);
    history.step_items.assign(workers, 0.0);
}

}  // namespace

void awf_end_step(AwfTimeSteps& history) {
    bool any = false;
    for (const double items : history.step_items) {
        any = any || items > 0.0;
    }
    if (!any) {
        return;
    }
    ++history.steps;
    const auto s = static_cast<double>(history.steps);
    for (std::size_t i = 0; i < history.records.size(); ++i) {
        if (history.step_items[i] > 0.0) {
            history.records[i].chunks = history.steps;
            history.records[i].weighted_time_s += s * history.step_time_s[i];
            history.records[i].weighted_items += s * history.step_items[i];
        }
        history.step_time_s[i] = 0.0;
        history.step_items[i] = 0.0;
    }
}

std::vector<double> awf_step_weights(const AwfTimeSteps& history) {
    std::vector<double> rates(history.records.size());
    for (std::size_t i = 0; i < rates.size(); ++i) {
        rates[i] = awf_rate(history.records[i]);
    }
    return awf_weights(rates);
}

AwfTimeStepPolicy::AwfTimeStepPolicy(int workers) : _weights(worker_count(workers), 1.0) {
    fit(_own, worker_count(workers));
}

void AwfTimeStepPolicy::attach(LoopHistory& loop) {
    _history = &loop.awf;
    fit(*_history, _weights.size());
    awf_end_step(*_history);
    _weights = awf_step_weights(*_history);
}

std::size_t AwfTimeStepPolicy::next(const ChunkRequest& request) {
    assert(valid_request(request));
    assert(static_cast<std::size_t>(request.workers) == _weights.size());
    if (request.remaining_items == request.total_items) {
        _batches.reset();
    }
    const FactoringBatches::Step step = _batches.take(request.remaining_items, request.workers);
    const double weight = _weights[static_cast<std::size_t>(request.worker)];
    return clamp_chunk(wf_chunk(weight, step.batch_remaining, request.workers), request.remaining_items);
}

void AwfTimeStepPolicy::record(const ChunkReport& report) {
    assert(valid_report(report, static_cast<int>(_weights.size())));
    if (!valid_report(report, static_cast<int>(_weights.size()))) {
        return;  // where assertions are off, a malformed report is dropped
    }
    const auto worker = static_cast<std::size_t>(report.worker);
    _history->step_time_s[worker] += report.busy_s;
    _history->step_items[worker] += static_cast<double>(report.items);
}

}  // namespace wq::chunk
