#pragma once
/// @file
/// Choosing MPI's threading level at run time, for programs that let their users pick it
/// (`--threading funneled`). libwq works at every level (wq::CoordinatorMode); the level must be
/// known before MPI starts, hence a look at the command line before it is parsed properly:
/// @code
///   const auto level = wq::parse_threading(wq::threading_argument(argc, argv).value_or("multiple"),
///                                          /*fallback=*/boost::mpi::threading::multiple);
///   boost::mpi::environment env(argc, argv, level);
/// @endcode

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/mpi/environment.hpp>

namespace wq {

/// The names parse_threading() accepts: "multiple", "serialized", "funneled", "single".
[[nodiscard]] std::vector<std::string> threading_names();

/// The level called `name`; throws wq::ConfigError naming the known levels for any other name.
[[nodiscard]] boost::mpi::threading::level parse_threading(std::string_view name);

/// As parse_threading(), but `fallback` for an unknown name (the program's own option parser then
/// reports it properly, once MPI is up and every rank can agree on the error).
[[nodiscard]] boost::mpi::threading::level parse_threading(std::string_view name,
                                                           boost::mpi::threading::level fallback) noexcept;

/// The value of `--threading NAME` or `--threading=NAME` in the command line, if there is one (the
/// last, like most option parsers).
[[nodiscard]] std::optional<std::string> threading_argument(int argc, const char* const* argv);

}  // namespace wq
