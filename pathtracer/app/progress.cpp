#include "progress.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace pt::app {
namespace {

// "12.3 s", "4m05s", "2h07m".
std::string duration_text(double seconds) {
    std::array<char, 32> text{};
    if (seconds < 60.0) {
        std::snprintf(text.data(), text.size(), "%.1f s", seconds);
    } else if (seconds < 3600.0) {
        const auto s = static_cast<long>(seconds);
        std::snprintf(text.data(), text.size(), "%ldm%02lds", s / 60, s % 60);
    } else {
        const auto m = static_cast<long>(seconds / 60.0);
        std::snprintf(text.data(), text.size(), "%ldh%02ldm", m / 60, m % 60);
    }
    return text.data();
}

}  // namespace

std::string progress_text(std::size_t done, std::size_t total, double elapsed_s,
                          std::optional<FrameProgress> frames) {
    const double fraction = total == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total);
    const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
    std::array<char, 160> text{};
    if (done == 0 || rate <= 0.0) {
        std::snprintf(text.data(), text.size(), "%zu/%zu rows (%.0f%%), ETA ?", done, total,
                      std::floor(100.0 * fraction));
    } else {
        const double eta_s = static_cast<double>(total - std::min(done, total)) / rate;
        std::snprintf(text.data(), text.size(), "%zu/%zu rows (%.0f%%), %.1f rows/s, ETA %s", done, total,
                      std::floor(100.0 * fraction), rate, duration_text(eta_s).c_str());
    }
    if (frames) {
        return std::to_string(frames->done) + "/" + std::to_string(frames->total) + " frames, " + text.data();
    }
    return text.data();
}

std::string progress_bar(std::size_t done, std::size_t total, double elapsed_s, int width,
                         std::optional<FrameProgress> frames) {
    const double fraction =
        total == 0 ? 1.0 : static_cast<double>(std::min(done, total)) / static_cast<double>(total);
    const auto filled = static_cast<std::size_t>(std::floor(fraction * width));
    return "[" + std::string(filled, '#') + std::string(static_cast<std::size_t>(width) - filled, '-') +
           "] " + progress_text(done, total, elapsed_s, frames);
}

ProgressMeter::ProgressMeter(std::FILE* out, bool terminal, double interval_s)
    : _out(out), _terminal(terminal), _interval_s(interval_s) {}

void ProgressMeter::update(std::size_t done, std::size_t total, std::optional<FrameProgress> frames) {
    const auto now = Clock::now();
    const double elapsed_s = std::chrono::duration<double>(now - _start).count();
    if (_terminal) {
        // Redraw in place; spaces wipe what a longer previous line left.
        const std::string bar = "pathtracer: " + progress_bar(done, total, elapsed_s, 30, frames);
        const std::string padding(_drawn > bar.size() ? _drawn - bar.size() : 0, ' ');
        std::fprintf(_out, "\r%s%s", bar.c_str(), padding.c_str());
        std::fflush(_out);
        _drawn = bar.size();
        return;
    }
    if (std::chrono::duration<double>(now - _last_line).count() < _interval_s) {
        return;
    }
    _last_line = now;
    std::fprintf(_out, "pathtracer: %s\n", progress_text(done, total, elapsed_s, frames).c_str());
}

void ProgressMeter::finish() {
    if (_drawn == 0) {
        return;
    }
    std::fprintf(_out, "\r%s\r", std::string(_drawn, ' ').c_str());
    std::fflush(_out);
    _drawn = 0;
}

}  // namespace pt::app
