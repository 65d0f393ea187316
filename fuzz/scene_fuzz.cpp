// libFuzzer target: scene files. The input is the JSON text; parse_scene() may only throw
// pt::SceneFileError (pt::Error), never nlohmann-json's own exceptions or anything else.

#include <cstddef>
#include <cstdint>
#include <string>

#include <pt/scene_file.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)pt::parse_scene(text, "fuzz.json");
    } catch (const pt::Error&) {
        // A bad scene file, named with its line and key.
    }
    return 0;
}
