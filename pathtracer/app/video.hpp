#pragma once
// --video: the frames of an animation assembled into an H.264 MP4 by Debian's ffmpeg, found on PATH
// at run time and started with posix_spawn (no shell, so no file name is ever interpreted).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace pt::app {

/// The first executable `name` in the directories of the PATH environment variable, or none.
std::optional<std::filesystem::path> find_on_path(const std::string& name);

/// The ffmpeg --video needs; throws UsageError ("ffmpeg was not found on PATH; ...") without one.
std::filesystem::path require_ffmpeg();

/// A fresh, empty directory under the temporary directory ($TMPDIR or /tmp) for the frames of a
/// video that is wanted without --output; removed, with what is in it, when this object goes.
class ScratchDirectory {
public:
    /// Creates the directory; throws pt::Error if it cannot.
    ScratchDirectory();
    ScratchDirectory(const ScratchDirectory&) = delete;
    ScratchDirectory& operator=(const ScratchDirectory&) = delete;
    ~ScratchDirectory();

    /// Where it is.
    [[nodiscard]] const std::filesystem::path& path() const { return _path; }

private:
    std::filesystem::path _path;
};

/// Makes `video` (an .mp4) of `frames`, the image files of frames 0, 1, ... in order: runs `ffmpeg
/// -framerate FPS -i ... -c:v libx264 -pix_fmt yuv420p` on links to them under uniform names in a
/// scratch directory (so any --output pattern works), padding an odd width or height with one black
/// column or row (yuv420p needs even sizes). Writes to a temporary name renamed over `video`, so no
/// half-written video is left. Throws pt::Error (one sentence) if ffmpeg cannot be run or fails.
void make_video(const std::filesystem::path& ffmpeg, const std::vector<std::filesystem::path>& frames,
                double fps, const std::filesystem::path& video);

}  // namespace pt::app
