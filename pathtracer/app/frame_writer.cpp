#include "frame_writer.hpp"

#include <algorithm>
#include <cassert>

#include <pt/checksum.hpp>
#include <pt/image_io.hpp>

namespace pt::app {

FrameWriter::FrameWriter(int width, int height, int frames, std::optional<OutputPattern> output)
    : _width(width),
      _height(height),
      _output(std::move(output)),
      _checksums(static_cast<std::size_t>(frames)) {}

void FrameWriter::add_row(std::size_t item, std::span<const Vec3> pixels) {
    const auto height = static_cast<std::size_t>(_height);
    const std::size_t frame = item / height;
    const int row = static_cast<int>(item % height);
    assert(frame < _checksums.size() && pixels.size() == static_cast<std::size_t>(_width));
    auto found = _in_flight.find(frame);
    if (found == _in_flight.end()) {
        found = _in_flight.emplace(frame, InFlight{Framebuffer(_width, _height), _height}).first;
        _in_flight_max = std::max(_in_flight_max, _in_flight.size());
    }
    std::copy(pixels.begin(), pixels.end(), found->second.image.row(row).begin());
    if (--found->second.rows_missing > 0) {
        return;
    }
    // The frame is complete: keep its checksum, write it, and let its memory go.
    const Framebuffer& image = found->second.image;
    _checksums[frame] = checksum(image);
    if (_output) {
        write_image(image, _output->path(static_cast<int>(frame)));
    }
    _in_flight.erase(found);
    ++_frames_done;
}

}  // namespace pt::app
