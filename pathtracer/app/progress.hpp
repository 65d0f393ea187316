#pragma once
// Progress of a render on rank 0's stderr, fed by libwq's coordinator as rows arrive
// (wq::Options::on_progress), so that it costs the other ranks nothing.

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>

namespace pt::app {

/// Frames of an animation complete so far, and in all.
struct FrameProgress {
    std::size_t done = 0;   ///< Frames whose every row has arrived.
    std::size_t total = 0;  ///< Frames of the animation.
};

/// "96/192 rows (50%), 123.4 rows/s, ETA 0.8 s": `done` of `total` rows after `elapsed_s` seconds,
/// the rate so far, and the time left at that rate ("ETA ?" before the first row; "4m05s" and
/// "2h07m" for long ones). An animation's frames come first: "3/100 frames, 96/19200 rows ...".
std::string progress_text(std::size_t done, std::size_t total, double elapsed_s,
                          std::optional<FrameProgress> frames = std::nullopt);

/// `progress_text` behind a bar of `width` characters: "[#####-----] 96/192 rows ...".
std::string progress_bar(std::size_t done, std::size_t total, double elapsed_s, int width,
                         std::optional<FrameProgress> frames = std::nullopt);

/// Shows progress on a stream. On a terminal it redraws a bar in place (carriage return) and clears
/// it when done, so the lines that follow start clean; elsewhere (a file, a pipe, mpirun's
/// forwarding) it prints a plain line at most every `interval_s` seconds, none before the first
/// interval has passed, so short renders print nothing.
class ProgressMeter {
public:
    ProgressMeter(std::FILE* out, bool terminal, double interval_s);
    ProgressMeter(const ProgressMeter&) = delete;
    ProgressMeter& operator=(const ProgressMeter&) = delete;
    ~ProgressMeter() { finish(); }

    /// `done` of `total` rows are in (and `frames` of an animation). Called from one thread at a
    /// time (libwq's coordinator).
    void update(std::size_t done, std::size_t total, std::optional<FrameProgress> frames = std::nullopt);
    /// Clears the bar, if one is drawn. Call when no update() can run any more.
    void finish();

    /// How often libwq should call update(): often enough for a smooth bar, or as often as lines go.
    [[nodiscard]] double update_interval_s() const { return _terminal ? 0.1 : _interval_s; }

private:
    using Clock = std::chrono::steady_clock;
    std::FILE* _out;
    bool _terminal;
    double _interval_s;
    Clock::time_point _start = Clock::now();
    Clock::time_point _last_line = _start;
    std::size_t _drawn = 0;  // characters of the bar on the terminal's line; 0: none
};

}  // namespace pt::app
