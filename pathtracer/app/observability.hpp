#pragma once
// The --trace and --costs files, from what libwq recorded (wq::Options::trace and record_costs).

#include <filesystem>
#include <string>
#include <vector>

#include <wq/stats.hpp>

namespace pt::app {

/// The report's events as a Chrome trace (wq::write_chrome_trace): JSON for Perfetto and
/// chrome://tracing, one complete event per chunk of rows.
std::string chrome_trace(const wq::RunReport& report);

/// "item,rank,seconds", then one line per row of the image in row order: the rank that rendered it
/// and its render time on that rank's threads (libwq times a range body row by row when it records
/// costs; see wq::Options::record_costs).
std::string costs_csv(const wq::RunReport& report);

/// The costs of a file that costs_csv() wrote (for --strategy auto, which simulates on them), indexed
/// by item: every item from 0 to the last exactly once, ranks >= 0, seconds >= 0 and finite. Throws
/// UsageError naming the file and line for anything else.
std::vector<wq::ItemCost> read_costs_csv(const std::filesystem::path& path);

}  // namespace pt::app
