/// @file
/// Parsing of chunk-policy specifications ("gss", "fixed:8", "wf:1,2", ...) into ChunkPolicy objects.

#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>

#include <wq/chunk/af.hpp>
#include <wq/chunk/awf.hpp>
#include <wq/chunk/awf_time_step.hpp>
#include <wq/chunk/fac2.hpp>
#include <wq/chunk/fixed.hpp>
#include <wq/chunk/gss.hpp>
#include <wq/chunk/mfsc.hpp>
#include <wq/chunk/ss.hpp>
#include <wq/chunk/tss.hpp>
#include <wq/chunk/wf.hpp>
#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>

namespace wq {

namespace {

[[noreturn]] void fail(std::string_view spec, const std::string& problem) {
    throw ConfigError("chunk policy '" + std::string(spec) + "': " + problem);
}

[[noreturn]] void fail_unknown(std::string_view spec) {
    std::string expected;
    for (const std::string& name : chunk_policy_names()) {
        if (!expected.empty()) {
            expected += ", ";
        }
        expected += name;
    }
    throw ConfigError("unknown chunk policy '" + std::string(spec) + "' (expected one of: " + expected + ")");
}

// The whole of `text` as a positive integer (digits only: no sign, no spaces, no suffix).
std::optional<std::size_t> parse_positive_integer(std::string_view text) {
    std::size_t value = 0;
    const char* const end = text.data() + text.size();
    // from_chars accepts neither '+' nor spaces; a leading '-' only for signed types.
    const auto [stop, ec] = std::from_chars(text.data(), end, value);
    if (text.empty() || ec != std::errc{} || stop != end || value == 0) {
        return std::nullopt;
    }
    return value;
}

// The whole of `text` as a positive finite decimal number.
std::optional<double> parse_weight(std::string_view text) {
    double value = 0.0;
    const char* const end = text.data() + text.size();
    const auto [stop, ec] = std::from_chars(text.data(), end, value, std::chars_format::general);
    if (text.empty() || ec != std::errc{} || stop != end || !std::isfinite(value) || !(value > 0.0)) {
        return std::nullopt;
    }
    return value;
}

std::unique_ptr<ChunkPolicy> make_fixed(std::string_view spec, std::optional<std::string_view> parameter) {
    const std::optional<std::size_t> k = parameter ? parse_positive_integer(*parameter) : std::nullopt;
    if (!k) {
        fail(spec, "K must be a positive integer");
    }
    return std::make_unique<chunk::FixedPolicy>(*k);
}

std::unique_ptr<ChunkPolicy> make_wf(std::string_view spec, std::optional<std::string_view> parameter,
                                     int workers) {
    if (!parameter) {
        fail(spec, "expected one positive weight per worker, e.g. 'wf:1,2'");
    }
    std::vector<double> weights;
    std::string_view rest = *parameter;
    while (true) {
        const std::size_t comma = rest.find(',');
        const std::string_view item = rest.substr(0, comma);
        const std::optional<double> weight = parse_weight(item);
        if (!weight) {
            fail(spec, "weight " + std::to_string(weights.size() + 1) + " ('" + std::string(item) +
                           "') is not a positive finite number");
        }
        weights.push_back(*weight);
        if (comma == std::string_view::npos) {
            break;
        }
        rest.remove_prefix(comma + 1);
    }
    if (weights.size() != static_cast<std::size_t>(workers)) {
        fail(spec, std::to_string(weights.size()) + (weights.size() == 1 ? " weight" : " weights") +
                       " given for " + std::to_string(workers) + (workers == 1 ? " worker" : " workers"));
    }
    return std::make_unique<chunk::WfPolicy>(std::move(weights));
}

}  // namespace

std::unique_ptr<ChunkPolicy> make_chunk_policy(std::string_view spec, int workers) {
    if (workers < 1) {
        fail(spec, "needs at least one worker, got " + std::to_string(workers));
    }
    // "name" or "name:parameter"; the parameter may be empty ("fixed:"), which is not the same as none.
    const std::size_t colon = spec.find(':');
    const std::string_view name = spec.substr(0, colon);
    std::optional<std::string_view> parameter;
    if (colon != std::string_view::npos) {
        parameter = spec.substr(colon + 1);
    }

    if (name == "fixed" || name == "fsc") {
        return make_fixed(spec, parameter);
    }
    if (name == "wf") {
        return make_wf(spec, parameter, workers);
    }

    // The remaining rules take no parameter: "gss:3" is a mistake, not "gss".
    const bool known = name == "ss" || name == "mfsc" || name == "gss" || name == "tss" || name == "fac2" ||
                       name == "awf" || name == "awf-b" || name == "awf-c" || name == "awf-d" ||
                       name == "awf-e" || name == "af";
    if (!known) {
        fail_unknown(spec);
    }
    if (parameter) {
        fail(spec, "'" + std::string(name) + "' takes no parameter");
    }
    if (name == "ss") {
        return std::make_unique<chunk::SsPolicy>();
    }
    if (name == "mfsc") {
        return std::make_unique<chunk::MfscPolicy>();
    }
    if (name == "gss") {
        return std::make_unique<chunk::GssPolicy>();
    }
    if (name == "tss") {
        return std::make_unique<chunk::TssPolicy>();
    }
    if (name == "fac2") {
        return std::make_unique<chunk::Fac2Policy>();
    }
    if (name == "awf") {
        return std::make_unique<chunk::AwfTimeStepPolicy>(workers);
    }
    if (name == "awf-b") {
        return std::make_unique<chunk::AwfPolicy>(chunk::AwfVariant::batch, workers);
    }
    if (name == "awf-c") {
        return std::make_unique<chunk::AwfPolicy>(chunk::AwfVariant::chunk, workers);
    }
    if (name == "awf-d") {
        return std::make_unique<chunk::AwfPolicy>(chunk::AwfVariant::batch_elapsed, workers);
    }
    if (name == "awf-e") {
        return std::make_unique<chunk::AwfPolicy>(chunk::AwfVariant::chunk_elapsed, workers);
    }
    return std::make_unique<chunk::AfPolicy>(workers);
}

std::vector<std::string> chunk_policy_names() {
    return {"ss",  "fixed:K", "mfsc",  "gss",   "tss",   "fac2", "wf:W0,W1,...",
            "awf", "awf-b",   "awf-c", "awf-d", "awf-e", "af"};
}

}  // namespace wq

namespace wq {

ChunkPolicySpec::ChunkPolicySpec(std::string spec) : _name(std::move(spec)) {}

ChunkPolicySpec::ChunkPolicySpec(std::string name, ChunkPolicyFactory make)
    : _name(std::move(name)), _make(std::move(make)) {
    if (!_make)
        throw ConfigError("chunk policy '" + _name + "' was given without a function that makes it");
}

std::unique_ptr<ChunkPolicy> ChunkPolicySpec::make(int workers) const {
    if (!_make)
        return make_chunk_policy(_name, workers);
    std::unique_ptr<ChunkPolicy> policy = _make(workers);
    if (!policy)
        throw ConfigError("chunk policy '" + _name + "': its factory made no policy");
    return policy;
}

}  // namespace wq
