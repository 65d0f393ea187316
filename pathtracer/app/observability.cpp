#include "observability.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <wq/trace.hpp>

#include "options.hpp"

namespace pt::app {

std::string chrome_trace(const wq::RunReport& report) {
    std::ostringstream out;
    wq::write_chrome_trace(out, report);
    return out.str();
}

std::string costs_csv(const wq::RunReport& report) {
    std::string csv = "item,rank,seconds\n";
    csv.reserve(csv.size() + report.costs.size() * 24);
    std::array<char, 64> line{};
    for (std::size_t item = 0; item < report.costs.size(); ++item) {
        const wq::ItemCost& cost = report.costs[item];
        std::snprintf(line.data(), line.size(), "%zu,%d,%.9f\n", item, cost.rank, cost.seconds);
        csv += line.data();
    }
    return csv;
}

std::vector<wq::ItemCost> read_costs_csv(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in)
        throw UsageError("Cannot read the cost file " + path.string() + ".");
    std::vector<wq::ItemCost> costs;
    std::vector<bool> seen;
    std::string line;
    for (std::size_t number = 1; std::getline(in, line); ++number) {
        if (number == 1 && line.rfind("item", 0) == 0)
            continue;  // the header
        if (line.empty())
            continue;
        const auto bad = [&](const std::string& what) {
            return UsageError("The cost file " + path.string() + ", line " + std::to_string(number) + ": " +
                              what + " (expected 'item,rank,seconds').");
        };
        std::size_t item = 0;
        int rank = -1;
        double seconds = 0.0;
        char tail = 0;
        if (std::sscanf(line.c_str(), "%zu,%d,%lf%c", &item, &rank, &seconds, &tail) != 3)
            throw bad("'" + line + "' is not three numbers");
        if (rank < 0 || !std::isfinite(seconds) || seconds < 0.0)
            throw bad("a negative rank or time");
        if (item >= (std::size_t{1} << 32U))
            throw bad("item " + std::to_string(item) + " is out of range");
        if (item >= costs.size()) {
            costs.resize(item + 1);
            seen.resize(item + 1, false);
        }
        if (seen[item])
            throw bad("item " + std::to_string(item) + " appears twice");
        seen[item] = true;
        costs[item] = wq::ItemCost{rank, seconds};
    }
    for (std::size_t item = 0; item < seen.size(); ++item) {
        if (!seen[item])
            throw UsageError("The cost file " + path.string() + " has no line for item " +
                             std::to_string(item) + ".");
    }
    return costs;
}

}  // namespace pt::app
