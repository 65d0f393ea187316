#pragma once

/// @file
/// The SimGrid settings of WQ_SIM_TEST_CFG (items as after --cfg=, separated by spaces), for the
/// tests that run wq::sim. scripts/test-sanitizers sets contexts/factory:thread: SimGrid's default
/// contexts switch stacks behind AddressSanitizer's back, which then reports our frames on an
/// actor's stack as used after return; with one thread per actor every stack is a thread's own.

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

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

}  // namespace wq::test
