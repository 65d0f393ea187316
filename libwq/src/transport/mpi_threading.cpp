#include <wq/error.hpp>
#include <wq/mpi_threading.hpp>

namespace wq {
namespace {

using Level = boost::mpi::threading::level;

struct NamedLevel {
    std::string_view name;
    Level level;
};

constexpr NamedLevel levels[] = {{"multiple", boost::mpi::threading::multiple},
                                 {"serialized", boost::mpi::threading::serialized},
                                 {"funneled", boost::mpi::threading::funneled},
                                 {"single", boost::mpi::threading::single}};

}  // namespace

std::vector<std::string> threading_names() {
    std::vector<std::string> names;
    for (const auto& named : levels)
        names.emplace_back(named.name);
    return names;
}

Level parse_threading(std::string_view name) {
    for (const auto& named : levels) {
        if (named.name == name)
            return named.level;
    }
    throw ConfigError("unknown MPI threading level '" + std::string(name) +
                      "' (expected one of: multiple, serialized, funneled, single)");
}

Level parse_threading(std::string_view name, Level fallback) noexcept {
    for (const auto& named : levels) {
        if (named.name == name)
            return named.level;
    }
    return fallback;
}

std::optional<std::string> threading_argument(int argc, const char* const* argv) {
    std::optional<std::string> value;
    constexpr std::string_view flag = "--threading";
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (arg == flag && i + 1 < argc)
            value = argv[++i];
        else if (arg.starts_with(flag) && arg.size() > flag.size() && arg[flag.size()] == '=')
            value = std::string(arg.substr(flag.size() + 1));
    }
    return value;
}

}  // namespace wq
