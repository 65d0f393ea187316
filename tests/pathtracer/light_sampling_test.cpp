#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <pt/light_sampling.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>
#include <pt/scene.hpp>
#include <pt/trig.hpp>

namespace {

constexpr double kPi = std::numbers::pi;

// Index of the light in smallpt's Cornell box, and of the ceiling.
constexpr int kCornellLight = 8;
constexpr int kCornellCeiling = 5;

/// Caps of several heights and axes: tiny, a third, a hemisphere, most and all of the sphere.
std::vector<pt::SphereCap> some_caps() {
    const pt::Vec3 c{1.0, -2.0, 3.0};
    return {{c, 2.0, {0.0, -1.0, 0.0}, 0.01},
            {c, 2.0, pt::normalize(pt::Vec3{1.0, 2.0, -3.0}), 2.0 / 3.0},
            {c, 2.0, {1.0, 0.0, 0.0}, 2.0},
            {c, 2.0, {0.0, 0.0, 1.0}, 3.5},
            {c, 2.0, pt::normalize(pt::Vec3{0.05, 1.0, 0.0}), 4.0}};
}

/// cos alpha of the point `y` of `cap`: its height along the axis over the radius.
double cos_alpha(const pt::SphereCap& cap, const pt::Vec3& y) {
    return pt::dot(y - cap.center, cap.axis) / cap.radius;
}

TEST(LightSamplingTest, cap_area_is_two_pi_r_h) {
    EXPECT_DOUBLE_EQ((pt::SphereCap{{}, 3.0, {0.0, 0.0, 1.0}, 6.0}.area()), 4.0 * kPi * 9.0);
    EXPECT_DOUBLE_EQ((pt::SphereCap{{}, 3.0, {0.0, 0.0, 1.0}, 0.5}.area()), 2.0 * kPi * 1.5);
}

TEST(LightSamplingTest, sampled_points_lie_on_the_sphere_inside_the_cap) {
    for (const pt::SphereCap& cap : some_caps()) {
        pt::PathSampler sampler({1, 2, 3, 4});
        for (int i = 0; i < 4000; ++i) {
            const double u1 = sampler.next();
            const double u2 = sampler.next();
            const pt::Vec3 y = pt::sample_cap_point(cap, u1, u2);
            ASSERT_NEAR(pt::length(y - cap.center), cap.radius, 1e-12 * cap.radius) << cap.height;
            ASSERT_GE(cos_alpha(cap, y), 1.0 - cap.height / cap.radius - 1e-12) << cap.height;
        }
        // The extremes of the unit square map to the pole and to the rim.
        EXPECT_NEAR(cos_alpha(cap, pt::sample_cap_point(cap, 0.0, 0.3)), 1.0, 1e-15);
        EXPECT_NEAR(cos_alpha(cap, pt::sample_cap_point(cap, 1.0 - 0x1p-53, 0.3)),
                    1.0 - cap.height / cap.radius, 1e-12);
    }
}

TEST(LightSamplingTest, samples_are_uniform_by_area) {
    // Uniform by area <=> cos alpha uniform on [1 - h/R, 1] (the hat-box theorem: area is linear in
    // height) and the azimuth uniform. So E[cos alpha] = 1 - h/(2R), half the samples lie in the
    // upper half of the height, and the component across the axis averages to zero. A sampler
    // uniform in alpha, or in solid angle around another point, would fail these.
    constexpr int kSamples = 4000;
    for (const pt::SphereCap& cap : some_caps()) {
        pt::PathSampler sampler({5, 6, 0, 1});
        const double hr = cap.height / cap.radius;
        double sum_cos = 0.0;
        int upper = 0;
        pt::Vec3 sum_across;
        for (int i = 0; i < kSamples; ++i) {
            const double u1 = sampler.next();
            const double u2 = sampler.next();
            const pt::Vec3 y = pt::sample_cap_point(cap, u1, u2);
            const double c = cos_alpha(cap, y);
            sum_cos += c;
            upper += c > 1.0 - hr / 2.0 ? 1 : 0;
            sum_across += (y - cap.center) * (1.0 / cap.radius) - cap.axis * c;
        }
        // cos alpha is uniform on an interval of length h/R: standard deviation (h/R)/sqrt(12).
        const double se_cos = hr / std::sqrt(12.0 * kSamples);
        EXPECT_NEAR(sum_cos / kSamples, 1.0 - hr / 2.0, 4.0 * se_cos) << cap.height;
        EXPECT_NEAR(static_cast<double>(upper) / kSamples, 0.5, 4.0 * std::sqrt(0.25 / kSamples))
            << cap.height;
        // Each across-axis component has a variance of at most E[sin^2 alpha] / 2 <= 1/2.
        const double se_across = std::sqrt(0.5 / kSamples);
        EXPECT_LT(pt::length(sum_across * (1.0 / kSamples)), 4.0 * se_across) << cap.height;
    }
}

/// A scene holding only a sphere of radius `r` at the origin that emits 1.
pt::Scene lone_light(double r) {
    pt::Scene scene;
    scene.spheres = {{r, {0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, {}, pt::Material::diffuse}};
    scene.camera = {{0.0, 0.0, -1e3}, {0.0, 0.0, 1.0}};  // starts the rays far outside it
    return scene;
}

/// Monte-Carlo estimate of the solid angle `cap` subtends from `x`, the mean of |cos_y| A / dist^2
/// over area samples y, with its standard error; points not seen first from `x` are counted too.
std::pair<double, double> solid_angle(const pt::SphereCap& cap, const pt::Vec3& x, int samples) {
    pt::PathSampler sampler({9, 9, 1, 2});
    double sum = 0.0;
    double sum2 = 0.0;
    for (int i = 0; i < samples; ++i) {
        const double u1 = sampler.next();
        const double u2 = sampler.next();
        const pt::Vec3 y = pt::sample_cap_point(cap, u1, u2);
        const pt::Vec3 to_y = y - x;
        const double dist2 = pt::dot(to_y, to_y);
        const double cos_y = std::fabs(pt::dot(pt::normalize(y - cap.center), pt::normalize(to_y)));
        const double v = cos_y * cap.area() / dist2;
        sum += v;
        sum2 += v * v;
    }
    const double mean = sum / samples;
    const double variance = sum2 / samples - mean * mean;  // 0, up to rounding, from the centre
    return {mean, std::sqrt((variance > 0.0 ? variance : 0.0) / (samples - 1))};
}

TEST(LightSamplingTest, facing_cap_subtends_the_spheres_cone) {
    // From outside at distance d a sphere subtends the cone of half-angle asin(R/d), solid angle
    // 2 pi (1 - sqrt(1 - R^2/d^2)); the facing cap is exactly what is seen, so its area samples
    // must integrate to that.
    constexpr double kR = 2.0;
    const pt::Scene scene = lone_light(kR);
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    ASSERT_EQ(emitters.size(), 1u);
    ASSERT_FALSE(emitters[0].wall_cap);
    for (const double d : {2.0002, 2.1, 3.0, 10.0, 1000.0}) {
        const pt::Vec3 x = pt::normalize(pt::Vec3{1.0, -2.0, 0.5}) * d;
        const pt::SphereCap cap = pt::cap_to_sample(scene, emitters[0], x);
        EXPECT_NEAR(cap.height, kR - kR * kR / d, 1e-5 * cap.height + 1e-15) << d;
        EXPECT_NEAR(pt::dot(cap.axis, pt::normalize(x)), 1.0, 1e-15) << d;
        const auto [omega, se] = solid_angle(cap, x, 4000);
        const double expected = 2.0 * kPi * (1.0 - std::sqrt(1.0 - kR * kR / (d * d)));
        EXPECT_NEAR(omega, expected, 4.0 * se + 1e-6 * expected) << d;
    }
}

TEST(LightSamplingTest, from_inside_the_whole_sphere_subtends_four_pi) {
    constexpr double kR = 2.0;
    const pt::Scene scene = lone_light(kR);
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    for (const pt::Vec3& x : {pt::Vec3{0.0, 0.0, 0.0}, pt::Vec3{1.5, 0.0, 0.5}, pt::Vec3{0.0, -2.0, 0.0}}) {
        const pt::SphereCap cap = pt::cap_to_sample(scene, emitters[0], x);
        EXPECT_EQ(cap.height, 2.0 * kR);
        const auto [omega, se] = solid_angle(cap, x, 4000);
        if (pt::length(x) < kR) {
            EXPECT_NEAR(omega, 4.0 * kPi, 4.0 * se + 1e-12);
        }
        EXPECT_TRUE(std::isfinite(omega));
    }
}

TEST(LightSamplingTest, cornell_box_has_one_light_cut_down_to_what_the_ceiling_lets_through) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    ASSERT_EQ(emitters.size(), 1u);
    EXPECT_EQ(emitters[0].sphere, kCornellLight);
    ASSERT_TRUE(emitters[0].wall_cap);
    const pt::SphereCap& cap = *emitters[0].wall_cap;
    const pt::Sphere& light = scene.spheres[kCornellLight];
    const pt::Sphere& ceiling = scene.spheres[kCornellCeiling];
    EXPECT_EQ(cap.center, light.center);
    EXPECT_EQ(cap.radius, light.radius);
    EXPECT_NEAR(cap.axis.x, 0.0, 1e-15);
    EXPECT_NEAR(cap.axis.y, -1.0, 1e-15);
    EXPECT_NEAR(cap.axis.z, 0.0, 1e-15);
    // The light dips 0.27 below the ceiling's top; the ceiling is a sphere of radius 1e5 and drops by
    // r^2 / 2e5 ~ 0.0016 at the rim (r ~ 17.9), where the cap ends: h = 0.27 / (1 + 600 / 1e5)
    // to first order, 0.26839.
    EXPECT_GT(cap.height, 0.2683);
    EXPECT_LT(cap.height, 0.2685);
    EXPECT_GT(cap.height, 0.27 / (1.0 + 600.0 / 1e5));  // grown a little, never shrunk
    // The rim lies on the ceiling's surface (up to the 1e-6 safety growth).
    const double rim_cos = 1.0 - cap.height / cap.radius;
    const pt::Vec3 rim =
        cap.center +
        (cap.axis * rim_cos + pt::Vec3{1.0, 0.0, 0.0} * std::sqrt(1.0 - rim_cos * rim_cos)) * cap.radius;
    EXPECT_NEAR(pt::length(rim - ceiling.center), ceiling.radius, 1e-5);
}

TEST(LightSamplingTest, the_wall_cap_is_used_only_inside_its_wall) {
    // Inside the box (and on the ceiling's inner surface, where rounding may put a point just outside
    // the ceiling's sphere) only the part of the light below the ceiling can be seen: the wall cap.
    // Above the ceiling (where a higher camera starts some camera rays) the rest of the light can
    // be seen too, so the cap must be the one facing the point, which is much higher.
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    ASSERT_EQ(emitters.size(), 1u);
    ASSERT_TRUE(emitters[0].wall_cap);
    EXPECT_EQ(emitters[0].wall, kCornellCeiling);
    const double wall_height = emitters[0].wall_cap->height;
    const pt::Sphere& ceiling = scene.spheres[kCornellCeiling];
    const double ceiling_y = ceiling.center.y + ceiling.radius;  // the top of the box, below the light
    for (const pt::Vec3& x : {pt::Vec3{50.0, 40.0, 81.6}, pt::Vec3{50.0, ceiling_y, 81.6},
                              pt::Vec3{50.0, ceiling_y + 0.5 * pt::kWallTolerance, 81.6}}) {
        EXPECT_TRUE(pt::within_wall(ceiling, x)) << x.y;
        EXPECT_EQ(pt::cap_to_sample(scene, emitters[0], x).height, wall_height) << x.y;
    }
    const pt::Vec3 above{-400.0, 90.0, 81.6};  // beside the light, above the ceiling
    EXPECT_FALSE(pt::within_wall(ceiling, above));
    const pt::SphereCap cap = pt::cap_to_sample(scene, emitters[0], above);
    EXPECT_GT(cap.height, 100.0 * wall_height);
    const pt::Sphere& light = scene.spheres[kCornellLight];
    EXPECT_NEAR(pt::dot(cap.axis, pt::normalize(above - light.center)), 1.0, 1e-12);
}

TEST(LightSamplingTest, camera_rays_starting_outside_the_wall_give_the_same_bits_with_both_kernels) {
    // The eye 20 higher: the top rows' camera rays start above the ceiling (y up to about 101), where
    // the wall cap does not hold, while the central ray, which chooses the wall, starts inside.
    pt::Scene scene = pt::cornell_box();
    scene.camera.origin.y += 20.0;
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    ASSERT_EQ(emitters.size(), 1u);
    ASSERT_TRUE(emitters[0].wall_cap);
    pt::RenderSettings settings{24, 18, 8};
    settings.integrator = pt::Integrator::nee;
    settings.kernel = pt::Kernel::scalar;
    const pt::Framebuffer scalar = pt::render(scene, settings, 2);
    settings.kernel = pt::Kernel::packet;
    const pt::Framebuffer packet = pt::render(scene, settings, 2);
    ASSERT_EQ(scalar.size(), packet.size());
    EXPECT_EQ(std::memcmp(scalar.data(), packet.data(), scalar.size() * sizeof(pt::Vec3)), 0);
    for (std::size_t i = 0; i < packet.size(); ++i) {
        const pt::Vec3& v = packet.data()[i];
        ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) << i;
    }
}

TEST(LightSamplingTest, lowest_wall_cap_wins_and_glass_or_walls_away_from_the_camera_do_not_count) {
    pt::Scene scene;
    scene.camera = {{0.0, -140.0, 0.0}, {0.0, 1.0, 0.0}};  // rays start at the origin
    const pt::Vec3 grey{0.5, 0.5, 0.5};
    scene.spheres = {
        {10.0, {0.0, 12.0, 0.0}, {4.0, 4.0, 4.0}, {}, pt::Material::diffuse},  // light, 2..22 on y
        {20.0, {0.0, -15.0, 0.0}, {}, grey, pt::Material::diffuse},            // up to y = 5
        {18.0, {0.0, -15.0, 0.0}, {}, grey, pt::Material::glass},              // up to y = 3, glass
        {30.0, {0.0, -27.0, 0.0}, {}, grey, pt::Material::specular},           // up to y = 3
        {11.3, {20.0, 5.0, 0.0}, {}, grey, pt::Material::diffuse},             // not around the camera
    };
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    ASSERT_EQ(emitters.size(), 1u);
    ASSERT_TRUE(emitters[0].wall_cap);
    // The mirror's cut, (Rw + Re - D)(Rw + D - Re) / (2 D) = 1 * 59 / 78: the light's lowest 1 (up to
    // y = 3), less on the curved rim. The glass would cut 35/54, the last sphere 0.053.
    EXPECT_NEAR(emitters[0].wall_cap->height, 59.0 / 78.0, 1e-5);
    EXPECT_NEAR(emitters[0].wall_cap->axis.y, -1.0, 1e-15);

    // A light no wall cuts keeps no wall cap; one entirely outside the wall cannot get one either.
    scene.spheres.resize(1);
    EXPECT_FALSE(pt::find_emitters(scene)[0].wall_cap);
    scene.spheres.push_back({1.5, {0.0, 0.0, 0.0}, {}, grey, pt::Material::diffuse});
    EXPECT_FALSE(pt::find_emitters(scene)[0].wall_cap);
}

/// Where a ray from `origin` along `direction` first meets the scene, and the normal there facing
/// the ray, computed as the integrators compute a path vertex.
struct Vertex {
    pt::Vec3 x;
    pt::Vec3 nl;
};
Vertex vertex(const pt::Scene& scene, const pt::Vec3& origin, const pt::Vec3& direction) {
    const pt::Ray ray{origin, pt::normalize(direction)};
    pt::Hit hit;
    EXPECT_TRUE(scene.intersect(ray, hit));
    const pt::Vec3 x = ray.at(hit.t);
    const pt::Vec3 n = pt::normalize(x - scene.spheres[static_cast<std::size_t>(hit.index)].center);
    return {x, pt::dot(n, ray.direction) < 0.0 ? n : -n};
}

TEST(LightSamplingTest, the_cap_to_sample_covers_every_point_of_the_light_a_vertex_sees) {
    // This is what keeps NEE unbiased: shoot rays in all directions above each vertex and check
    // that every one that hits the light first hits it inside the cap sampled from there.
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    const pt::Sphere& light = scene.spheres[kCornellLight];
    const std::vector<Vertex> vertices = {
        vertex(scene, {50.0, 40.0, 81.6}, {0.0, -1.0, 0.0}),  // floor below the light
        vertex(scene, {5.0, 40.0, 5.0}, {0.0, -1.0, 0.0}),    // floor in a corner
        vertex(scene, {50.0, 40.0, 81.6}, {-1.0, 0.6, 0.1}),  // left wall
        vertex(scene, {68.2, 40.0, 81.6}, {0.0, 1.0, 0.0}),   // ceiling just beside the light
        vertex(scene, {50.0, 81.5, 81.6}, {0.0, 1.0, 0.0}),   // ceiling inside the light sphere
        {{50.0, 81.5, 81.6}, {0.0, -1.0, 0.0}},               // a point in the air inside the light
    };
    for (const Vertex& v : vertices) {
        const pt::SphereCap cap = pt::cap_to_sample(scene, emitters[0], v.x);
        pt::PathSampler sampler({11, 0, 0, 0});
        int hits = 0;
        for (int i = 0; i < 200000; ++i) {
            // A uniform direction on the sphere, turned into the vertex's hemisphere.
            const double z = 1.0 - 2.0 * sampler.next();
            const pt::CosSin phi = pt::cos_sin_turns(sampler.next());
            const double r = std::sqrt(1.0 - z * z);
            pt::Vec3 w{r * phi.cos, r * phi.sin, z};
            if (pt::dot(w, v.nl) < 0.0) {
                w = -w;
            }
            pt::Hit hit;
            if (!scene.intersect({v.x, w}, hit) || hit.index != kCornellLight) {
                continue;
            }
            ++hits;
            const pt::Vec3 y = v.x + w * hit.t;
            ASSERT_GE(pt::dot(y - light.center, cap.axis), cap.radius - cap.height)
                << "vertex (" << v.x.x << ", " << v.x.y << ", " << v.x.z << ") cap height " << cap.height;
        }
        EXPECT_GT(hits, 0) << "vertex (" << v.x.x << ", " << v.x.y << ", " << v.x.z << ")";
    }
}

TEST(LightSamplingTest, cornell_box_caps_are_the_lower_of_wall_and_facing_cap) {
    const pt::Scene scene = pt::cornell_box();
    const std::vector<pt::Emitter> emitters = pt::find_emitters(scene);
    const double wall_height = emitters[0].wall_cap->height;
    // From the floor the facing cap is ~71 high: the wall cap is sampled.
    EXPECT_EQ(pt::cap_to_sample(scene, emitters[0], {50.0, 0.0, 81.6}).height, wall_height);
    // Just beside the light the light is seen edge-on: a facing cap lower than the wall cap.
    const Vertex beside = vertex(scene, {68.2, 40.0, 81.6}, {0.0, 1.0, 0.0});
    const pt::SphereCap facing = pt::cap_to_sample(scene, emitters[0], beside.x);
    EXPECT_LT(facing.height, wall_height);
    EXPECT_GT(facing.height, 0.0);
    // Inside the light sphere there is no facing cap: the wall cap again.
    EXPECT_EQ(pt::cap_to_sample(scene, emitters[0], {50.0, 81.5, 81.6}).height, wall_height);
}

}  // namespace
