// The injected heterogeneity of wq/testing.hpp: parsing, validation and the delays themselves.

#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include <wq/error.hpp>
#include <wq/testing.hpp>

#include "../util/splitmix64.hpp"

namespace wq::testing {

std::vector<double> parse_slowdown(std::string_view spec, int ranks) {
    std::vector<double> factors;
    if (spec.empty())
        return factors;
    const auto bad = [&](std::string_view part, const std::string& why) {
        return ConfigError("slowdown '" + std::string(spec) + "': '" + std::string(part) + "' " + why);
    };
    while (!spec.empty()) {
        const auto comma = spec.find(',');
        const std::string_view part = spec.substr(0, comma);
        spec = comma == std::string_view::npos ? std::string_view{} : spec.substr(comma + 1);
        const auto equals = part.find('=');
        if (equals == std::string_view::npos)
            throw bad(part, "is not of the form RANK=FACTOR");
        const std::string_view rank_text = part.substr(0, equals);
        const std::string_view factor_text = part.substr(equals + 1);
        int rank = -1;
        const auto [rank_end, rank_error] =
            std::from_chars(rank_text.data(), rank_text.data() + rank_text.size(), rank);
        if (rank_error != std::errc{} || rank_end != rank_text.data() + rank_text.size() ||
            rank_text.empty()) {
            throw bad(part, "does not start with a rank number");
        }
        if (rank < 0 || rank >= ranks)
            throw bad(part, "names a rank outside 0.." + std::to_string(ranks - 1));
        double factor = 0.0;
        const auto [factor_end, factor_error] =
            std::from_chars(factor_text.data(), factor_text.data() + factor_text.size(), factor);
        if (factor_error != std::errc{} || factor_end != factor_text.data() + factor_text.size() ||
            factor_text.empty()) {
            throw bad(part, "does not end with a number");
        }
        if (!(factor >= 1.0) || factor > 1e6)
            throw bad(part, "has a factor outside 1..1e6");
        if (factors.size() <= static_cast<std::size_t>(rank))
            factors.resize(static_cast<std::size_t>(rank) + 1, 1.0);
        factors[static_cast<std::size_t>(rank)] = factor;
    }
    return factors;
}

void Heterogeneity::validate(int ranks) const {
    if (slowdown.size() > static_cast<std::size_t>(ranks)) {
        throw ConfigError("slowdown names " + std::to_string(slowdown.size()) + " ranks but the run has " +
                          std::to_string(ranks));
    }
    for (double factor : slowdown) {
        if (!(factor >= 1.0) || factor > 1e6)
            throw ConfigError("a slowdown factor must be a number from 1 to 1e6");
    }
    if (!(random_delay_s >= 0.0) || random_delay_s > 3600.0)
        throw ConfigError("random delay must be from 0 to 3600 seconds");
}

double Heterogeneity::extra_s(int rank, Range range, double body_s) const {
    const auto r = static_cast<std::size_t>(rank);
    double extra = r < slowdown.size() ? (slowdown[r] - 1.0) * body_s : 0.0;
    if (random_delay_s > 0.0) {
        for (std::size_t item = range.first; item < range.end(); ++item) {
            // 53 random bits keyed by (seed, item): a uniform double in [0, 1).
            const auto bits = detail::splitmix64(delay_seed ^ detail::splitmix64(item)) >> 11U;
            extra += random_delay_s * static_cast<double>(bits) * 0x1.0p-53;
        }
    }
    return extra;
}

bool Heterogeneity::none() const {
    for (double factor : slowdown) {
        if (factor != 1.0)
            return false;
    }
    return random_delay_s == 0.0;
}

namespace {

// The shortest text that reads back as exactly `value`, so that a described run can be replayed.
std::string exact(double value) {
    std::array<char, 32> text{};
    const auto [end, error] = std::to_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc{} ? std::string(text.data(), end) : std::to_string(value);
}

}  // namespace

std::string Heterogeneity::describe() const {
    if (none())
        return "";
    std::string text = "slowdown";
    for (double factor : slowdown)
        text += " " + exact(factor);
    return text + " random delay " + exact(random_delay_s) + " s, delay seed " + std::to_string(delay_seed);
}

}  // namespace wq::testing
