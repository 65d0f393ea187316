#pragma once
// The strategy and chunk-policy cases that the tests of libwq's collective calls (reduce, expand)
// run: every strategy, and master_worker with each of the given policies; named for GoogleTest.

#include <cctype>
#include <initializer_list>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <wq/strategy.hpp>

namespace wq::test {

/// A strategy and (for master_worker) its chunk policy; the other strategies get "fac2", unused.
struct Case {
    std::string strategy;
    std::string chunk;
};

/// Failing tests name the case, not its bytes. GoogleTest looks for this name.
inline void PrintTo(const Case& c, std::ostream* out) {  // NOLINT(readability-identifier-naming)
    *out << c.strategy << "/" << c.chunk;
}

/// Every strategy, master_worker once per policy of `policies`.
inline std::vector<Case> strategy_cases(std::initializer_list<const char*> policies) {
    std::vector<Case> cases;
    for (const auto& strategy : wq::strategy_names()) {
        if (strategy != "master_worker") {
            cases.push_back({strategy, "fac2"});
            continue;
        }
        for (const char* chunk : policies)
            cases.push_back({strategy, chunk});
    }
    return cases;
}

/// "strategy_chunk" with every character but letters and digits made '_': a test name.
inline std::string case_name(const ::testing::TestParamInfo<Case>& info) {
    std::string name = info.param.strategy + "_" + info.param.chunk;
    for (char& ch : name) {
        if (std::isalnum(static_cast<unsigned char>(ch)) == 0)
            ch = '_';
    }
    return name;
}

}  // namespace wq::test
