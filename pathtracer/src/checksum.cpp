#include <array>
#include <cstdio>
#include <vector>

#include <pt/checksum.hpp>

// Header-only use of xxHash: no library to link, and the hash is what the spec of XXH64 says.
#define XXH_INLINE_ALL
#include <xxhash.h>

namespace pt {

std::uint64_t row_digest(std::span<const Vec3> row) { return XXH64(row.data(), row.size_bytes(), 0); }

std::uint64_t combine_row_digests(std::span<const std::uint64_t> digests) {
    return XXH64(digests.data(), digests.size_bytes(), 0);
}

std::uint64_t checksum(const Framebuffer& framebuffer) {
    std::vector<std::uint64_t> digests(static_cast<std::size_t>(framebuffer.height()));
    for (int y = 0; y < framebuffer.height(); ++y)
        digests[static_cast<std::size_t>(y)] = row_digest(framebuffer.row(y));
    return combine_row_digests(digests);
}

std::uint64_t checksum(const Scene& scene) {
    std::vector<double> numbers;
    const auto add = [&numbers](const Vec3& v) {
        numbers.insert(numbers.end(), {v.x, v.y, v.z});
    };
    for (const Sphere& s : scene.spheres) {
        numbers.push_back(s.radius);
        add(s.center);
        add(s.emission);
        add(s.colour);
        numbers.push_back(static_cast<double>(s.material));
    }
    add(scene.camera.origin);
    add(scene.camera.direction);
    numbers.push_back(scene.camera.film_scale);
    // After the camera, so that a scene of spheres keeps the digest it had before other shapes.
    for (const Cylinder& c : scene.cylinders) {
        add(c.base);
        add(c.axis);
        numbers.insert(numbers.end(), {c.height, c.radius});
        add(c.colour);
        numbers.push_back(static_cast<double>(c.material));
    }
    for (const Triangle& t : scene.triangles) {
        add(t.v0);
        add(t.edge1);
        add(t.edge2);
        add(t.normal);
        add(t.colour);
        numbers.push_back(static_cast<double>(t.material));
    }
    // Motions only where there are some, so that a still scene's digest is what it always was.
    for (const SphereMotion& m : scene.motions) {
        numbers.push_back(static_cast<double>(m.sphere));
        add(m.sine.axis);
        numbers.insert(numbers.end(), {m.sine.amplitude, m.sine.period_frames, m.sine.phase_turns});
    }
    return XXH64(numbers.data(), numbers.size() * sizeof(double), 0);
}

std::string to_hex(std::uint64_t value) {
    std::array<char, 17> digits{};
    std::snprintf(digits.data(), digits.size(), "%016llx", static_cast<unsigned long long>(value));
    return {digits.data(), 16};
}

}  // namespace pt
