#pragma once
// Rank 0's side of an animation: rows of any frame arrive in any order, encoded at the precision the
// frames' files need (row_codec.hpp); a frame's buffer is made at its first row, and written and
// freed at its last, so memory holds only the frames in flight.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "image_assembler.hpp"
#include "output_pattern.hpp"
#include "row_codec.hpp"

namespace pt::app {

/// Assembles the frames 0..frames-1 of a width x height animation from rows, item = frame * height +
/// row, and writes each frame (if there is a pattern) as soon as its last row is in.
class FrameWriter {
public:
    /// A writer for `frames` frames of `width` x `height`; writes frame k to output->path(k), in the
    /// format its extension names, or nothing without a pattern. Rows come at row_precision() (that of
    /// the pattern's format, or digest alone without one).
    FrameWriter(int width, int height, int frames, std::optional<OutputPattern> output);

    /// The precision add_row() wants.
    [[nodiscard]] RowPrecision row_precision() const { return _precision; }

    /// Row `item % height` of frame `item / height`, as encode_row() made it at row_precision(). Each
    /// item once; rows may come in any order. A frame complete with this row is written (through a
    /// temporary file renamed into place, so no half-written frame is ever seen) and its buffer freed.
    /// Throws pt::ImageError if the write fails.
    void add_row(std::size_t item, std::span<const std::uint8_t> encoded);

    /// Where the frames go, if anywhere.
    [[nodiscard]] const std::optional<OutputPattern>& output() const { return _output; }
    /// Frames complete so far.
    [[nodiscard]] std::size_t frames_done() const { return _frames_done; }
    /// All frames of the animation.
    [[nodiscard]] std::size_t frames() const { return _checksums.size(); }
    /// The most frames that were held at once (begun, not yet complete).
    [[nodiscard]] std::size_t frames_in_flight_max() const { return _in_flight_max; }
    /// The checksum of each frame's linear framebuffer (pt::checksum), in frame order; complete
    /// once frames_done() == frames().
    [[nodiscard]] const std::vector<std::uint64_t>& checksums() const { return _checksums; }

private:
    struct InFlight {
        ImageAssembler image;
        int rows_missing;
    };

    int _width;
    int _height;
    std::optional<OutputPattern> _output;
    RowPrecision _precision;
    std::map<std::size_t, InFlight> _in_flight;  // by frame
    std::size_t _in_flight_max = 0;
    std::size_t _frames_done = 0;
    std::vector<std::uint64_t> _checksums;
};

}  // namespace pt::app
