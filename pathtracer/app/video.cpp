#include "video.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "options.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX declares it nowhere

namespace pt::app {
namespace {

/// The shortest text that reads back as `value` ("25", "29.97").
std::string number_text(double value) {
    std::array<char, 32> buffer{};
    const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    return {buffer.data(), result.ptr};
}

/// `path` for ffmpeg's image2 demuxer, which reads printf conversions in its input name: every '%'
/// of the directory doubled.
std::string escape_percent(const std::string& path) {
    std::string escaped;
    for (const char c : path) {
        escaped += c;
        if (c == '%') {
            escaped += '%';
        }
    }
    return escaped;
}

/// Runs `argv` (argv[0] a path) with stdin from /dev/null and stdout and stderr shared with us;
/// returns its exit status, or -1 if it did not exit normally. Throws pt::Error if it cannot start.
int run_program(const std::vector<std::string>& args) {
    std::vector<std::string> storage = args;
    std::vector<char*> argv;
    argv.reserve(storage.size() + 1);
    for (std::string& s : storage) {
        argv.push_back(s.data());
    }
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    pid_t pid = 0;
    const int started = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (started != 0) {
        throw pt::Error("Cannot run '" + args[0] + "' (" + std::strerror(started) + ").");
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            throw pt::Error("Lost track of '" + args[0] + "' (" + std::strerror(errno) + ").");
        }
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

std::optional<std::filesystem::path> find_on_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    if (path == nullptr) {
        return std::nullopt;
    }
    const std::string directories = path;
    std::size_t start = 0;
    while (start <= directories.size()) {
        std::size_t end = directories.find(':', start);
        if (end == std::string::npos) {
            end = directories.size();
        }
        // An empty entry means the working directory, as in the shell.
        const std::filesystem::path directory = end == start ? "." : directories.substr(start, end - start);
        const std::filesystem::path candidate = directory / name;
        std::error_code error;
        if (std::filesystem::is_regular_file(candidate, error) && ::access(candidate.c_str(), X_OK) == 0) {
            return candidate;
        }
        start = end + 1;
    }
    return std::nullopt;
}

std::filesystem::path require_ffmpeg() {
    if (auto ffmpeg = find_on_path("ffmpeg")) {
        return *ffmpeg;
    }
    throw UsageError("ffmpeg was not found on PATH; install Debian's ffmpeg or drop --video.");
}

ScratchDirectory::ScratchDirectory() {
    std::error_code error;
    std::string pattern = (std::filesystem::temp_directory_path(error) / "pathtracer-XXXXXX").string();
    if (error || ::mkdtemp(pattern.data()) == nullptr) {
        throw pt::Error("Cannot create a temporary directory for the video's frames (" +
                        std::string(std::strerror(errno)) + ").");
    }
    _path = pattern;
}

ScratchDirectory::~ScratchDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(_path, ignored);
}

void make_video(const std::filesystem::path& ffmpeg, const std::vector<std::filesystem::path>& frames,
                double fps, const std::filesystem::path& video) {
    // Uniform names for ffmpeg's image2 demuxer, whatever the --output pattern looked like.
    const ScratchDirectory links;
    const std::string extension = frames.empty() ? ".png" : frames.front().extension().string();
    for (std::size_t k = 0; k < frames.size(); ++k) {
        std::array<char, 32> name{};
        std::snprintf(name.data(), name.size(), "frame%06zu", k);
        std::error_code error;
        std::filesystem::create_symlink(std::filesystem::absolute(frames[k]),
                                        links.path() / (std::string(name.data()) + extension), error);
        if (error) {
            throw pt::Error("Cannot link frame " + std::to_string(k) + " for ffmpeg (" + error.message() +
                            ").");
        }
    }
    const std::filesystem::path target = std::filesystem::absolute(video);
    const std::filesystem::path partial = target.string() + ".partial";
    const std::vector<std::string> command = {
        ffmpeg.string(), "-nostdin", "-hide_banner", "-loglevel", "error", "-y", "-framerate",
        number_text(fps), "-start_number", "0", "-i",
        escape_percent(links.path().string()) + "/frame%06d" + extension,
        // yuv420p halves the chroma resolution, so both sides must be even: pad an odd one by a black line.
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4",
        partial.string()};
    const int status = run_program(command);
    std::error_code error;
    if (status != 0) {
        std::filesystem::remove(partial, error);
        throw pt::Error("ffmpeg could not make the video '" + video.string() + "' (exit status " +
                        std::to_string(status) + "); its messages are above.");
    }
    std::filesystem::rename(partial, target, error);
    if (error) {
        const std::string why = error.message();
        std::filesystem::remove(partial, error);
        throw pt::Error("Cannot move the video into place as '" + video.string() + "' (" + why + ").");
    }
}

}  // namespace pt::app
