#include "frame_writer.hpp"

#include <algorithm>
#include <cassert>

namespace pt::app {

FrameWriter::FrameWriter(int width, int height, int frames, std::optional<OutputPattern> output)
    : _width(width),
      _height(height),
      _output(std::move(output)),
      _precision(row_precision_for(_output ? std::optional(_output->path(0)) : std::nullopt)),
      _checksums(static_cast<std::size_t>(frames)) {}

void FrameWriter::add_row(std::size_t item, std::span<const std::uint8_t> encoded) {
    const auto height = static_cast<std::size_t>(_height);
    const std::size_t frame = item / height;
    const int row = static_cast<int>(item % height);
    assert(frame < _checksums.size());
    auto found = _in_flight.find(frame);
    if (found == _in_flight.end()) {
        found =
            _in_flight.emplace(frame, InFlight{ImageAssembler(_width, _height, _precision), _height}).first;
        _in_flight_max = std::max(_in_flight_max, _in_flight.size());
    }
    found->second.image.add_row(row, encoded);
    if (--found->second.rows_missing > 0) {
        return;
    }
    // The frame is complete: keep its checksum, write it, and let its memory go.
    const ImageAssembler& image = found->second.image;
    _checksums[frame] = image.checksum();
    if (_output) {
        image.write(_output->path(static_cast<int>(frame)));
    }
    _in_flight.erase(found);
    ++_frames_done;
}

}  // namespace pt::app
