#pragma once
// The file names of an animation's frames: --output with one printf-style integer conversion
// ("frames/f%04d.png"), which the frame number fills.

#include <cstddef>
#include <filesystem>
#include <string>

namespace pt::app {

/// A validated --output pattern of an animation. Only the file name (after the last '/') may hold
/// the conversion, which is `%d` with an optional `0` flag and a width of 1 to 20 (`%d`, `%04d`,
/// `%5d`); `%%` is a literal `%`. The pattern is filled by this class, never by printf, so nothing
/// else in it is interpreted.
class OutputPattern {
public:
    /// Parses `pattern`; throws UsageError (one sentence) unless it holds exactly one conversion, in
    /// its file name, and nothing else after a '%' but a second '%'.
    explicit OutputPattern(std::string pattern);

    /// The file of frame `frame` (>= 0): the pattern with the conversion replaced by the number and
    /// each `%%` by `%`.
    [[nodiscard]] std::filesystem::path path(int frame) const;

    /// The pattern as given.
    [[nodiscard]] const std::string& text() const { return _text; }

private:
    std::string _text;
    std::string _before;  // literal text before the conversion, %% already undone
    std::string _after;   // literal text after it
    bool _zero_pad = false;
    std::size_t _width = 0;
};

}  // namespace pt::app
