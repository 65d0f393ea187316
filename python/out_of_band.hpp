#pragma once
// Pickled values whose large buffers (NumPy arrays, bytearrays, anything that pickles with
// PickleBuffer) travel out of band, as pickle protocol 5 allows (PEP 574): the pickle stream holds
// only the objects' structure, and each buffer is copied once, straight from the array into the
// message, instead of into the stream and then into the message. On the receiving side the buffers
// are views of the received message, so an unpickled array uses the message's memory without a copy.
//
// A message: u64 buffer count k, u64 stream length, k x u64 buffer lengths, the stream, then each
// buffer at the next offset that is a multiple of 16 (a message's bytes are allocated 16-aligned, so
// an array of any NumPy type is aligned in place).
//
// Needs the GIL for everything.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/pybind11.h>

namespace wq_python {

namespace py = pybind11;
using Bytes = std::vector<std::uint8_t>;

/// A received message that Python views without a copy (the buffer protocol), alive as long as a
/// view of it is.
struct MessageBuffer {
    Bytes bytes;
};

/// Registers MessageBuffer as the module's private class _MessageBuffer.
inline void register_message_buffer(py::module_& module) {
    py::class_<MessageBuffer>(module, "_MessageBuffer", py::buffer_protocol(),
                              "The received bytes of a result, viewed by the arrays unpickled from it.")
        .def_buffer([](MessageBuffer& buffer) {
            return py::buffer_info(buffer.bytes.data(), 1, py::format_descriptor<std::uint8_t>::format(), 1,
                                   {static_cast<py::ssize_t>(buffer.bytes.size())}, {1});
        });
}

/// pickle.dumps and pickle.loads with buffers out of band.
class Pickler {
public:
    Pickler() {
        const py::module_ pickle = py::module_::import("pickle");
        _dumps = pickle.attr("dumps");
        _loads = pickle.attr("loads");
        _protocol = pickle.attr("HIGHEST_PROTOCOL").cast<int>();
    }

    /// `value` as a message. Raises what pickle raises.
    [[nodiscard]] Bytes dump(const py::handle& value) const {
        const py::list buffers;
        const py::object stream =
            _protocol >= 5 ? _dumps(value, _protocol, py::arg("buffer_callback") = buffers.attr("append"))
                           : _dumps(value, _protocol);
        char* stream_data = nullptr;
        Py_ssize_t stream_size = 0;
        if (PyBytes_AsStringAndSize(stream.ptr(), &stream_data, &stream_size) != 0)
            throw py::error_already_set();

        std::vector<py::buffer_info> views;  // each buffer's bytes, contiguous (PickleBuffer.raw())
        views.reserve(buffers.size());
        for (const py::handle buffer : buffers)
            views.push_back(py::buffer(buffer.attr("raw")()).request());
        const std::uint64_t count = views.size();
        std::size_t size = (2 + count) * sizeof(std::uint64_t) + static_cast<std::size_t>(stream_size);
        for (const auto& view : views)
            size = aligned(size) + static_cast<std::size_t>(view.size);

        Bytes message(size);
        std::size_t at = 0;
        const auto put = [&](const void* data, std::size_t bytes) {
            if (bytes != 0)
                std::memcpy(message.data() + at, data, bytes);
            at += bytes;
        };
        const auto stream_length = static_cast<std::uint64_t>(stream_size);
        put(&count, sizeof count);
        put(&stream_length, sizeof stream_length);
        for (const auto& view : views) {
            const auto length = static_cast<std::uint64_t>(view.size);
            put(&length, sizeof length);
        }
        put(stream_data, static_cast<std::size_t>(stream_size));
        for (const auto& view : views) {
            at = aligned(at);
            put(view.ptr, static_cast<std::size_t>(view.size));
        }
        return message;
    }

    /// The value of a message made by dump(); takes the bytes, which its buffers then view. Raises
    /// ValueError for bytes that are not such a message, and what pickle raises.
    [[nodiscard]] py::object load(Bytes&& bytes) const {
        std::size_t at = 0;
        const auto get = [&] {
            std::uint64_t value = 0;
            if (bytes.size() - at < sizeof value)
                throw py::value_error("wq: a truncated result message");
            std::memcpy(&value, bytes.data() + at, sizeof value);
            at += sizeof value;
            return value;
        };
        const std::uint64_t count = get();
        const std::uint64_t stream_length = get();
        if (count > bytes.size() / sizeof(std::uint64_t))
            throw py::value_error("wq: a result message with more buffers than bytes");
        std::vector<std::uint64_t> lengths(count);
        for (auto& length : lengths)
            length = get();
        if (bytes.size() - at < stream_length)
            throw py::value_error("wq: a result message shorter than its pickle stream");
        const std::size_t stream_at = at;
        at += stream_length;
        std::vector<std::pair<std::size_t, std::size_t>> ranges;  // each buffer's offset and length
        for (const std::uint64_t length : lengths) {
            at = aligned(at);
            if (at > bytes.size() || bytes.size() - at < length)
                throw py::value_error("wq: a result message shorter than its buffers");
            ranges.emplace_back(at, length);
            at += length;
        }
        if (at != bytes.size())
            throw py::value_error("wq: a result message longer than its contents");

        const py::object owner = py::cast(MessageBuffer{std::move(bytes)});
        const py::memoryview view(owner);
        const auto slice = [&](std::size_t offset, std::size_t length) -> py::object {
            return view[py::slice(static_cast<py::ssize_t>(offset), static_cast<py::ssize_t>(offset + length),
                                  1)];
        };
        if (ranges.empty())
            return _loads(slice(stream_at, stream_length));
        py::list views;
        for (const auto& [offset, length] : ranges)
            views.append(slice(offset, length));
        return _loads(slice(stream_at, stream_length), py::arg("buffers") = views);
    }

private:
    static std::size_t aligned(std::size_t offset) { return (offset + 15) / 16 * 16; }

    py::object _dumps;
    py::object _loads;
    int _protocol = 5;
};

}  // namespace wq_python
