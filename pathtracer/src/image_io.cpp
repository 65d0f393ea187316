#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <pt/error.hpp>
#include <pt/image_io.hpp>
#include <unistd.h>

#include "image_formats.hpp"

namespace pt {
namespace {

std::string lowercase(std::string s) {
    for (char& c : s) {
        if (c >= 'A' && c <= 'Z') {
            c = static_cast<char>(c - 'A' + 'a');
        }
    }
    return s;
}

// Built with += rather than "'" + s, which trips GCC 12's false -Wrestrict positive (PR 105329).
std::string quoted(const std::filesystem::path& path) {
    std::string text;
    text += '\'';
    text += path.string();
    text += '\'';
    return text;
}

/// A freshly created, uniquely named file next to the destination, deleted again unless committed.
///
/// Writing there and renaming means readers of the destination never see half an image.
class TemporaryFile {
public:
    explicit TemporaryFile(const std::filesystem::path& destination) : _destination(destination) {
        std::filesystem::path directory = destination.parent_path();
        if (directory.empty()) {
            directory = ".";
        }
        std::string stem;  // hidden, and recognisably ours: .<name>.tmp-<pid>-<attempt>
        stem += '.';
        stem += destination.filename().string();
        stem += ".tmp-";
        stem += std::to_string(::getpid());
        for (int attempt = 0;; ++attempt) {
            _path = directory / (stem + "-" + std::to_string(attempt));
            // 0666 so the final image gets the usual permissions allowed by the umask.
            const int fd = ::open(_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
            if (fd >= 0) {
                _file = ::fdopen(fd, "wb");
                if (_file == nullptr) {
                    ::close(fd);
                    discard();
                    throw ImageError("Cannot open a stream on " + quoted(_path) + ".");
                }
                return;
            }
            if (errno != EEXIST || attempt > 1000) {
                throw ImageError("Cannot create a file in " + quoted(directory) + ": " +
                                 std::strerror(errno) + ".");
            }
        }
    }

    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;

    ~TemporaryFile() {
        if (_file != nullptr) {
            std::fclose(_file);
        }
        if (!_committed) {
            discard();
        }
    }

    std::FILE* stream() { return _file; }

    /// Flushes the data to disk and renames the file to its destination.
    void commit() {
        const bool flushed = std::fflush(_file) == 0 && ::fsync(::fileno(_file)) == 0;
        const int saved_errno = errno;
        const bool closed = std::fclose(_file) == 0;
        _file = nullptr;
        if (!flushed || !closed) {
            throw ImageError("Writing " + quoted(_destination) +
                             " failed: " + std::strerror(flushed ? errno : saved_errno) + ".");
        }
        if (std::rename(_path.c_str(), _destination.c_str()) != 0) {
            throw ImageError("Cannot replace " + quoted(_destination) + ": " + std::strerror(errno) + ".");
        }
        _committed = true;
    }

private:
    void discard() noexcept {
        std::error_code ignored;
        std::filesystem::remove(_path, ignored);
    }

    std::filesystem::path _destination;
    std::filesystem::path _path;
    std::FILE* _file = nullptr;
    bool _committed = false;
};

}  // namespace

ImageFormat image_format_for(const std::filesystem::path& path) {
    const std::string extension = lowercase(path.extension().string());
    if (extension == ".png") {
        return ImageFormat::png;
    }
    if (extension == ".ppm") {
        return ImageFormat::ppm;
    }
    if (extension == ".pfm") {
        return ImageFormat::pfm;
    }
    throw ImageError("Cannot tell the image format of " + quoted(path) +
                     ": the file name must end in .png, .ppm or .pfm.");
}

std::uint8_t to_display_byte(double value) {
    const double clamped = value < 0.0 ? 0.0 : value > 1.0 ? 1.0 : value;
    // smallpt's rounding, kept as it is (it is not lround: they differ just below halves).
    const double scaled = std::pow(clamped, 1.0 / 2.2) * 255.0 + 0.5;
    return static_cast<std::uint8_t>(static_cast<int>(scaled));
}

DisplayImage to_display_image(const Framebuffer& framebuffer) {
    DisplayImage image{framebuffer.width(), framebuffer.height(), {}};
    image.rgb.reserve(3 * framebuffer.size());
    for (std::size_t i = 0; i < framebuffer.size(); ++i) {
        const Vec3& p = framebuffer.data()[i];
        image.rgb.push_back(to_display_byte(p.x));
        image.rgb.push_back(to_display_byte(p.y));
        image.rgb.push_back(to_display_byte(p.z));
    }
    return image;
}

void write_text_file(const std::filesystem::path& path, std::string_view contents) {
    TemporaryFile file(path);
    if (std::fwrite(contents.data(), 1, contents.size(), file.stream()) != contents.size()) {
        throw ImageError("Writing " + quoted(path) + " failed: " + std::strerror(errno) + ".");
    }
    file.commit();
}

void write_image(const Framebuffer& framebuffer, const std::filesystem::path& path) {
    const ImageFormat format = image_format_for(path);  // before creating any file
    if (format != ImageFormat::pfm) {
        write_image(to_display_image(framebuffer), path);
        return;
    }
    TemporaryFile file(path);
    try {
        detail::write_pfm(file.stream(), framebuffer);
    } catch (const ImageError& e) {
        throw ImageError("Cannot write " + quoted(path) + ": " + e.what());
    }
    file.commit();
}

void write_image(const DisplayImage& image, const std::filesystem::path& path) {
    const ImageFormat format = image_format_for(path);  // before creating any file
    if (format == ImageFormat::pfm)
        throw ImageError("Cannot write " + quoted(path) +
                         ": a PFM holds linear values, and this image has only display bytes.");
    TemporaryFile file(path);
    try {
        switch (format) {
            case ImageFormat::png:
                detail::write_png(file.stream(), image);
                break;
            case ImageFormat::ppm:
                detail::write_ppm(file.stream(), image);
                break;
            case ImageFormat::pfm:
                break;  // refused above
        }
    } catch (const ImageError& e) {
        throw ImageError("Cannot write " + quoted(path) + ": " + e.what());
    }
    file.commit();
}

}  // namespace pt
