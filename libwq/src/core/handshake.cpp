#include "handshake.hpp"

#include <algorithm>

#include <wq/error.hpp>

namespace wq::detail {

std::vector<Setting> settings_of(std::size_t items, const Options& options) {
    return {{"items", std::to_string(items)},
            {"strategy", options.strategy.name()},
            {"chunk policy", options.chunk.name()},
            {"prefetch", std::to_string(options.prefetch)},
            {"grain", std::to_string(options.grain)},
            {"seed", std::to_string(options.seed)},
            {"max message bytes", std::to_string(options.max_message_bytes)},
            {"coordinator", std::string(coordinator_mode_name(options.coordinator))},
            {"trace", options.trace ? "on" : "off"},
            {"record costs", options.record_costs ? "on" : "off"},
            {"application configuration", options.fingerprint},
            {"journal", options.journal.empty() ? "off"
                        : options.resume        ? "resumed"
                                                : "new"},
            {"retries", std::to_string(options.retries)},
            {"group size", std::to_string(options.group_size)},
            {"reissue", options.reissue ? "on" : "off"}};
}

std::string validate(const Options& options, const Transport& transport) {
    const int ranks = transport.size();
    if (!options.strategy.kind()) {
        try {
            (void)parse_strategy(options.strategy.name());
        } catch (const ConfigError& e) {
            return e.what();
        }
    }
    if (options.coordinator == CoordinatorMode::dedicated && ranks < 2) {
        return "coordinator mode 'dedicated' needs at least 2 ranks (rank 0 computes nothing), not " +
               std::to_string(ranks);
    }
    if (options.coordinator == CoordinatorMode::thread && transport.rank() == 0 &&
        !transport.supports_threads()) {
        return "coordinator mode 'thread' needs a transport that two threads may use at once (MPI "
               "initialised with MPI_THREAD_MULTIPLE); use 'auto' or 'inline'";
    }
    const int workers = options.coordinator == CoordinatorMode::dedicated ? ranks - 1 : ranks;
    try {
        (void)options.chunk.make(workers);
    } catch (const ConfigError& e) {
        return e.what();
    }
    if (options.prefetch < 0)
        return "prefetch must be at least 0, not " + std::to_string(options.prefetch);
    if (options.group_size < 0)
        return "the group size must be at least 0 (0 or 1: a single master), not " +
               std::to_string(options.group_size);
    if (options.group_size > 1 && options.strategy.kind() != StrategyKind::master_worker) {
        return "a group size (here " + std::to_string(options.group_size) +
               ") needs strategy master_worker, whose master it splits; strategy '" +
               options.strategy.name() + "' has none";
    }
    if (options.grain < 1)
        return "grain must be at least 1";
    if (options.max_message_bytes < (std::size_t{1} << 10U) ||
        options.max_message_bytes > (std::size_t{1} << 30U)) {
        return "the largest message must be from 1 KiB to 1 GiB, not " +
               std::to_string(options.max_message_bytes) + " bytes";
    }
    if (!(options.progress_interval_s >= 0.0))
        return "the progress interval must be at least 0 seconds";
    if (options.retries < 0 || options.retries > 1000)
        return "retries must be from 0 to 1000, not " + std::to_string(options.retries);
    if (!(options.journal_flush_s > 0.0))
        return "the journal's flush interval must be more than 0 seconds";
    if (!(options.silent_rank_s > 0.0) || options.silent_rank_s > 1e6)
        return "the silent-rank bound must be more than 0 seconds (and at most 1e6)";
    if (options.resume && options.journal.empty())
        return "resume needs a journal to resume from (Options::journal is empty)";
    return "";
}

std::string check_hellos(const std::vector<Hello>& hellos) {
    for (const Hello& hello : hellos) {
        if (!hello.problem.empty())
            return hello.problem;
    }
    const auto& reference = hellos[0].settings;
    for (std::size_t rank = 1; rank < hellos.size(); ++rank) {
        const auto& other = hellos[rank].settings;
        for (std::size_t i = 0; i < std::min(reference.size(), other.size()); ++i) {
            if (reference[i].value != other[i].value) {
                return "ranks were started with different configurations: rank 0 has " + reference[i].key +
                       " '" + reference[i].value + "' but rank " + std::to_string(rank) + " has '" +
                       other[i].value + "'";
            }
        }
        if (reference.size() != other.size())
            return "ranks run different versions of libwq";
    }
    return "";
}

}  // namespace wq::detail
