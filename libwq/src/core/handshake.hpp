#pragma once
// Internal: the configuration check before a run. Every rank announces its settings in `hello`
// (with any problem it can see alone); the coordinator compares them and answers `go` or
// `config_error`, so that every rank fails with the same sentence instead of some ranks waiting
// for the others forever.

#include <string>
#include <vector>

#include <wq/options.hpp>
#include <wq/transport.hpp>

#include "messages.hpp"

namespace wq::detail {

/// The settings every rank must agree on, in a fixed order.
[[nodiscard]] std::vector<Setting> settings_of(std::size_t items, const Options& options);

/// What this rank can check alone ("" if nothing is wrong). Rank 0 also checks that its transport
/// allows the coordinator mode asked for.
[[nodiscard]] std::string validate(const Options& options, const Transport& transport);

/// The first problem among the hellos, indexed by rank, or "" if the run may start.
[[nodiscard]] std::string check_hellos(const std::vector<Hello>& hellos);

}  // namespace wq::detail
