#pragma once

/// @file
/// The SimGrid settings of WQ_SIM_TEST_CFG (items as after --cfg=, separated by spaces), and
/// wq::sim::run with them, for the tests that run wq::sim. scripts/test-sanitizers sets
/// contexts/factory:thread: SimGrid's default contexts switch stacks behind AddressSanitizer's back, which
/// then reports our frames on an actor's stack as used after return; with one thread per actor every stack is
/// a thread's own.

#include <cstdlib>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <wq/sim_transport.hpp>

namespace wq::test {

/// The items of WQ_SIM_TEST_CFG, or none.
inline std::vector<std::string> sim_test_settings() {
    std::vector<std::string> settings;
    if (const char* extra = std::getenv("WQ_SIM_TEST_CFG")) {
        std::istringstream items(extra);
        for (std::string item; items >> item;)
            settings.push_back(item);
    }
    return settings;
}

/// wq::sim::run with the settings of WQ_SIM_TEST_CFG added to `config`'s.
inline wq::sim::Result run_sim(wq::sim::Config config, int ranks,
                               const std::function<void(wq::Transport&, int)>& body) {
    for (std::string& item : sim_test_settings())
        config.simgrid_config.push_back(std::move(item));
    return wq::sim::run(config, ranks, body);
}

}  // namespace wq::test
