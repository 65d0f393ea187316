#include "output_pattern.hpp"

#include <optional>

#include "options.hpp"

namespace pt::app {
namespace {

constexpr std::size_t kMaxWidth = 20;

[[noreturn]] void reject(const std::string& pattern, const std::string& why) {
    throw UsageError("--output '" + pattern +
                     "' with --frames must name each frame's file with one integer " +
                     "conversion such as %04d (frames/f%04d.png); " + why + ".");
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

}  // namespace

OutputPattern::OutputPattern(std::string pattern) : _text(std::move(pattern)) {
    const std::size_t last_slash = _text.rfind('/');
    const std::size_t name_start = last_slash == std::string::npos ? 0 : last_slash + 1;
    std::optional<std::size_t> conversion;  // where it starts
    std::string* literal = &_before;
    for (std::size_t i = 0; i < _text.size(); ++i) {
        if (_text[i] != '%') {
            *literal += _text[i];
            continue;
        }
        if (i + 1 < _text.size() && _text[i + 1] == '%') {
            *literal += '%';
            ++i;
            continue;
        }
        // A conversion: %[0][width]d.
        std::size_t j = i + 1;
        const bool zero = j < _text.size() && _text[j] == '0';
        if (zero) {
            ++j;
        }
        const std::size_t digits_start = j;
        while (j < _text.size() && is_digit(_text[j])) {
            ++j;
        }
        const std::string digits = _text.substr(digits_start, j - digits_start);
        if (j >= _text.size() || _text[j] != 'd') {
            const std::string seen = _text.substr(i, std::min(j + 1, _text.size()) - i);
            reject(_text, "'" + seen + "' is not one (only %d, %0Nd and %Nd are, and %% for a %)");
        }
        if (conversion) {
            reject(_text, "it holds two conversions");
        }
        if (i < name_start) {
            reject(_text, "the conversion must be in the file name, not in a directory");
        }
        if (digits.size() > 2 || (!digits.empty() && std::stoul(digits) > kMaxWidth)) {
            reject(_text, "a width of at most " + std::to_string(kMaxWidth) + " digits is enough");
        }
        conversion = i;
        _zero_pad = zero;
        _width = digits.empty() ? 0 : std::stoul(digits);
        literal = &_after;
        i = j;
    }
    if (!conversion) {
        reject(_text, "it holds none");
    }
}

std::filesystem::path OutputPattern::path(int frame) const {
    std::string number = std::to_string(frame);
    if (number.size() < _width) {
        number.insert(0, _width - number.size(), _zero_pad ? '0' : ' ');
    }
    return _before + number + _after;
}

}  // namespace pt::app
