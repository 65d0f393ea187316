// libFuzzer target: the path tracer's command-line parser. The input is the argument words after the
// program's name, one per line; parse_options() may only throw UsageError (or pt::Error).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <pt/error.hpp>

#include "options.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // Split into words first, then point argv at them: the strings must not move afterwards.
    std::vector<std::string> words{"pathtracer"};
    std::string word;
    for (std::size_t i = 0; i < size; ++i) {
        const char c = static_cast<char>(data[i]);
        if (c == '\n') {
            words.push_back(word);
            word.clear();
        } else if (c != '\0') {  // a real argv word cannot hold a NUL
            word += c;
        }
    }
    if (!word.empty())
        words.push_back(word);
    std::vector<const char*> argv;
    argv.reserve(words.size() + 1);
    for (const std::string& w : words)
        argv.push_back(w.c_str());
    argv.push_back(nullptr);
    try {
        (void)pt::app::parse_options(static_cast<int>(words.size()), argv.data());
    } catch (const pt::Error&) {
        // UsageError and the renderer's own errors: a user's mistake, reported as one sentence.
    }
    return 0;
}
