// Triangles, capped cylinders, the bounding volume hierarchy over triangles, OBJ meshes, and the
// order in which a scene resolves hits at equal distances (pt/triangle.hpp, pt/cylinder.hpp,
// pt/bvh.hpp, pt/obj_mesh.hpp, pt/scene.hpp).

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pt/bvh.hpp>
#include <pt/cylinder.hpp>
#include <pt/obj_mesh.hpp>
#include <pt/scene.hpp>
#include <pt/scene_file.hpp>
#include <pt/triangle.hpp>

#include "test_dir.hpp"

namespace {

using pt::Vec3;

// The unit right triangle in the plane z = 0, counter-clockwise seen from +z.
const pt::Triangle kTriangle = pt::make_triangle({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0},
                                                 {0.5, 0.5, 0.5}, pt::Material::diffuse);

pt::Ray along_z(double x, double y, double z, double dz = 1.0) { return {{x, y, z}, {0.0, 0.0, dz}}; }

TEST(TriangleTest, hits_inside_from_either_side) {
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, -2.0)), 2.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, 3.0, -1.0)), 3.0);
}

TEST(TriangleTest, misses_beside_and_beyond_the_hypotenuse) {
    EXPECT_EQ(kTriangle.intersect(along_z(-0.1, 0.5, -1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.5, -0.1, -1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.6, 0.6, -1.0)), 0.0);
}

TEST(TriangleTest, edges_and_vertices_graze_as_hits_and_just_outside_misses) {
    for (const auto& [x, y] : {std::pair{0.5, 0.0}, std::pair{0.0, 0.5}, std::pair{0.5, 0.5},
                               std::pair{0.0, 0.0}, std::pair{1.0, 0.0}, std::pair{0.0, 1.0}}) {
        EXPECT_EQ(kTriangle.intersect(along_z(x, y, -1.0)), 1.0) << x << "," << y;
    }
    EXPECT_EQ(kTriangle.intersect(along_z(0.5, -1e-12, -1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(-1e-12, 0.5, -1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.5 + 1e-12, 0.5, -1.0)), 0.0);
}

TEST(TriangleTest, a_ray_parallel_to_the_plane_misses_even_within_it) {
    EXPECT_EQ(kTriangle.intersect({{-1.0, 0.2, 1.0}, {1.0, 0.0, 0.0}}), 0.0);
    EXPECT_EQ(kTriangle.intersect({{-1.0, 0.2, 0.0}, {1.0, 0.0, 0.0}}), 0.0);
}

TEST(TriangleTest, a_triangle_behind_the_ray_is_not_hit) {
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, 1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, -1.0, -1.0)), 0.0);
}

TEST(TriangleTest, ignores_the_surface_a_ray_starts_on_within_the_epsilon) {
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, 0.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, 0.0, -1.0)), 0.0);
    EXPECT_EQ(kTriangle.intersect(along_z(0.25, 0.25, -0.5e-4)), 0.0);
    EXPECT_NEAR(kTriangle.intersect(along_z(0.25, 0.25, -2e-4)), 2e-4, 1e-18);
}

TEST(TriangleTest, the_normal_follows_the_winding) {
    EXPECT_EQ(kTriangle.normal, (Vec3{0.0, 0.0, 1.0}));
    const pt::Triangle reversed =
        pt::make_triangle({0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}, {}, pt::Material::diffuse);
    EXPECT_EQ(reversed.normal, (Vec3{0.0, 0.0, -1.0}));
}

TEST(TriangleTest, degenerate_triangles_are_recognised) {
    EXPECT_FALSE(pt::triangle_is_degenerate({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}));
    EXPECT_FALSE(pt::triangle_is_degenerate({0.0, 0.0, 0.0}, {1e6, 0.0, 0.0}, {0.0, 1e-3, 0.0}));
    EXPECT_TRUE(pt::triangle_is_degenerate({0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}, {2.0, 2.0, 2.0}));
    EXPECT_TRUE(pt::triangle_is_degenerate({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}, {0.0, 1.0, 0.0}));
    EXPECT_TRUE(pt::triangle_is_degenerate({5.0, 5.0, 5.0}, {5.0, 5.0, 5.0}, {5.0, 5.0, 5.0}));
}

// A cylinder of radius 1 from y = 0 to y = 2 around the y axis.
const pt::Cylinder kCylinder{{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0},    2.0, 1.0,
                             {0.5, 0.5, 0.5}, pt::Material::glass};

void expect_hit(const pt::Ray& ray, double t, pt::CylinderPart part, const Vec3& normal) {
    const pt::CylinderHit hit = kCylinder.intersect(ray);
    EXPECT_NEAR(hit.t, t, 1e-12) << ray.origin.x << "," << ray.origin.y << "," << ray.origin.z;
    EXPECT_EQ(hit.part, part);
    const Vec3 n = kCylinder.normal_at(ray.at(hit.t), hit.part);
    EXPECT_NEAR(n.x, normal.x, 1e-12);
    EXPECT_NEAR(n.y, normal.y, 1e-12);
    EXPECT_NEAR(n.z, normal.z, 1e-12);
}

TEST(CylinderTest, hits_the_side_from_outside) {
    expect_hit({{-5.0, 1.0, 0.0}, {1.0, 0.0, 0.0}}, 4.0, pt::CylinderPart::side, {-1.0, 0.0, 0.0});
    expect_hit({{0.0, 0.5, 7.0}, {0.0, 0.0, -1.0}}, 6.0, pt::CylinderPart::side, {0.0, 0.0, 1.0});
}

TEST(CylinderTest, misses_beside_above_and_below) {
    EXPECT_EQ(kCylinder.intersect({{-5.0, 1.0, 1.5}, {1.0, 0.0, 0.0}}).t, 0.0);
    EXPECT_EQ(kCylinder.intersect({{-5.0, 2.5, 0.0}, {1.0, 0.0, 0.0}}).t, 0.0);
    EXPECT_EQ(kCylinder.intersect({{-5.0, -0.5, 0.0}, {1.0, 0.0, 0.0}}).t, 0.0);
}

TEST(CylinderTest, hits_either_cap) {
    expect_hit({{0.5, 5.0, 0.0}, {0.0, -1.0, 0.0}}, 3.0, pt::CylinderPart::top, {0.0, 1.0, 0.0});
    expect_hit({{0.5, -3.0, 0.0}, {0.0, 1.0, 0.0}}, 3.0, pt::CylinderPart::base, {0.0, -1.0, 0.0});
    // Obliquely: the top cap at (0.5, 2, 0), well inside the rim.
    const Vec3 d = pt::normalize(Vec3{0.5, -1.0, 0.0});
    const pt::CylinderHit hit = kCylinder.intersect({{0.0, 3.0, 0.0}, d});
    EXPECT_EQ(hit.part, pt::CylinderPart::top);
    EXPECT_NEAR(hit.t, std::sqrt(1.25), 1e-12);
}

TEST(CylinderTest, a_ray_from_inside_hits_the_far_wall_or_cap) {
    expect_hit({{0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}}, 1.0, pt::CylinderPart::side, {1.0, 0.0, 0.0});
    expect_hit({{0.5, 1.0, 0.0}, {-1.0, 0.0, 0.0}}, 1.5, pt::CylinderPart::side, {-1.0, 0.0, 0.0});
    expect_hit({{0.0, 1.0, 0.0}, {0.0, 1.0, 0.0}}, 1.0, pt::CylinderPart::top, {0.0, 1.0, 0.0});
    expect_hit({{0.0, 1.0, 0.0}, {0.0, -1.0, 0.0}}, 1.0, pt::CylinderPart::base, {0.0, -1.0, 0.0});
}

TEST(CylinderTest, a_ray_along_the_axis_meets_only_the_caps) {
    expect_hit({{0.3, -5.0, 0.0}, {0.0, 1.0, 0.0}}, 5.0, pt::CylinderPart::base, {0.0, -1.0, 0.0});
    EXPECT_EQ(kCylinder.intersect({{2.0, -5.0, 0.0}, {0.0, 1.0, 0.0}}).t, 0.0);
    // Along the side's surface: no side hit, but the rim belongs to the caps.
    expect_hit({{1.0, -5.0, 0.0}, {0.0, 1.0, 0.0}}, 5.0, pt::CylinderPart::base, {0.0, -1.0, 0.0});
}

TEST(CylinderTest, a_tangent_ray_grazes_the_side) {
    expect_hit({{-5.0, 1.0, 1.0}, {1.0, 0.0, 0.0}}, 5.0, pt::CylinderPart::side, {0.0, 0.0, 1.0});
}

TEST(CylinderTest, the_far_side_and_the_surface_a_ray_starts_on_are_not_hit) {
    EXPECT_EQ(kCylinder.intersect({{5.0, 1.0, 0.0}, {1.0, 0.0, 0.0}}).t, 0.0);  // behind the ray
    EXPECT_EQ(kCylinder.intersect({{1.0, 1.0, 0.0}, {1.0, 0.0, 0.0}}).t, 0.0);  // leaving outwards
    expect_hit({{1.0, 1.0, 0.0}, {-1.0, 0.0, 0.0}}, 2.0, pt::CylinderPart::side, {-1.0, 0.0, 0.0});
    EXPECT_EQ(kCylinder.intersect({{0.5, 2.0, 0.0}, {0.0, 1.0, 0.0}}).t, 0.0);  // leaving the top cap
    expect_hit({{0.5, 2.0, 0.0}, {0.0, -1.0, 0.0}}, 2.0, pt::CylinderPart::base, {0.0, -1.0, 0.0});
}

TEST(CylinderTest, an_oblique_axis_gives_the_same_distances) {
    // The same cylinder turned so that its axis is (1, 1, 1) / sqrt(3): a ray through its middle,
    // perpendicular to the axis, meets the side at distance 5 - 1.
    const Vec3 axis = pt::normalize(Vec3{1.0, 1.0, 1.0});
    const pt::Cylinder c{{0.0, 0.0, 0.0}, axis, 2.0, 1.0, {}, pt::Material::diffuse};
    const Vec3 middle = axis * 1.0;
    const Vec3 across = pt::normalize(Vec3{1.0, -1.0, 0.0});
    const pt::CylinderHit hit = c.intersect({middle - across * 5.0, across});
    EXPECT_EQ(hit.part, pt::CylinderPart::side);
    EXPECT_NEAR(hit.t, 4.0, 1e-12);
}

/// Brute force: triangles from the last to the first, strictly nearer replacing (the rule Bvh keeps).
void brute_force(const std::vector<pt::Triangle>& triangles, const pt::Ray& ray, double& nearest,
                 int& index) {
    for (int i = static_cast<int>(triangles.size()); i-- > 0;) {
        const double t = triangles[static_cast<std::size_t>(i)].intersect(ray);
        if (t != 0.0 && t < nearest) {
            nearest = t;
            index = i;
        }
    }
}

/// A height field of 20 x 20 quads (800 triangles sharing edges and vertices), 60 random triangles
/// in the same box, and exact copies of 20 of them later in the list (ties at every hit).
std::vector<pt::Triangle> test_soup(std::mt19937_64& random) {
    std::uniform_real_distribution<double> coordinate(-10.0, 10.0);
    std::vector<pt::Triangle> triangles;
    const auto height = [](int i, int j) {
        return std::sin(0.7 * i) * std::cos(0.4 * j);
    };
    for (int i = 0; i < 20; ++i) {
        for (int j = 0; j < 20; ++j) {
            const Vec3 a{i - 10.0, height(i, j), j - 10.0};
            const Vec3 b{i - 9.0, height(i + 1, j), j - 10.0};
            const Vec3 c{i - 9.0, height(i + 1, j + 1), j - 9.0};
            const Vec3 d{i - 10.0, height(i, j + 1), j - 9.0};
            triangles.push_back(pt::make_triangle(a, b, c, {}, pt::Material::diffuse));
            triangles.push_back(pt::make_triangle(a, c, d, {}, pt::Material::diffuse));
        }
    }
    while (triangles.size() < 860) {
        const Vec3 a{coordinate(random), coordinate(random), coordinate(random)};
        const Vec3 b{coordinate(random), coordinate(random), coordinate(random)};
        const Vec3 c{coordinate(random), coordinate(random), coordinate(random)};
        if (!pt::triangle_is_degenerate(a, b, c)) {
            triangles.push_back(pt::make_triangle(a, b, c, {}, pt::Material::diffuse));
        }
    }
    for (std::size_t k = 800; k < 820; ++k) {
        triangles.push_back(triangles[k]);
    }
    return triangles;
}

/// Rays from random points in and around the box: towards random points, towards vertices and edge
/// midpoints of the triangles (grazing), and along the axes (zero direction components).
std::vector<pt::Ray> test_rays(const std::vector<pt::Triangle>& triangles, std::mt19937_64& random) {
    std::uniform_real_distribution<double> coordinate(-15.0, 15.0);
    std::uniform_int_distribution<std::size_t> pick(0, triangles.size() - 1);
    std::vector<pt::Ray> rays;
    for (int k = 0; k < 6000; ++k) {
        const Vec3 from{coordinate(random), coordinate(random), coordinate(random)};
        const pt::Triangle& t = triangles[pick(random)];
        Vec3 to;
        switch (k % 6) {
            case 0:
                to = {coordinate(random), coordinate(random), coordinate(random)};
                break;
            case 1:
                to = t.v0;
                break;
            case 2:
                to = t.v0 + t.edge1;
                break;
            case 3:
                to = t.v0 + t.edge1 * 0.5;
                break;
            case 4:
                to = t.v0 + (t.edge1 + t.edge2) * 0.5;
                break;
            default:
                to = from + Vec3{0.0, k % 12 < 6 ? 1.0 : -1.0, 0.0};
                break;
        }
        if (!(to == from)) {
            rays.push_back({from, pt::normalize(to - from)});
        }
    }
    return rays;
}

TEST(BvhTest, finds_what_brute_force_finds_over_many_random_rays_ties_included) {
    std::mt19937_64 random(20261217);
    const std::vector<pt::Triangle> triangles = test_soup(random);
    const pt::Bvh bvh(triangles);
    ASSERT_EQ(bvh.size(), triangles.size());
    EXPECT_GT(bvh.node_count(), triangles.size() / pt::Bvh::kLeafSize);
    int hits = 0;
    int ties = 0;
    for (const pt::Ray& ray : test_rays(triangles, random)) {
        double expected_t = pt::Scene::kFarAway;
        int expected = -1;
        brute_force(triangles, ray, expected_t, expected);
        double t = pt::Scene::kFarAway;
        int index = -1;
        bvh.intersect(triangles, ray, t, index);
        ASSERT_EQ(index, expected) << "ray from " << ray.origin.x << "," << ray.origin.y << ","
                                   << ray.origin.z;
        ASSERT_EQ(t, expected_t);
        if (expected >= 0) {
            ++hits;
            // A tie: another triangle at exactly the same distance.
            for (std::size_t i = 0; i < triangles.size(); ++i) {
                if (static_cast<int>(i) != expected && triangles[i].intersect(ray) == expected_t) {
                    ++ties;
                    break;
                }
            }
        }
        // Something else (a sphere) already at the nearest triangle's distance keeps the hit...
        if (expected >= 0) {
            double other_t = expected_t;
            int other = -1;
            bvh.intersect(triangles, ray, other_t, other);
            EXPECT_EQ(other, -1);
            EXPECT_EQ(other_t, expected_t);
        }
        // ...and one nearer than every triangle is never replaced.
        double bound = expected_t * 0.5;
        int found = -1;
        bvh.intersect(triangles, ray, bound, found);
        EXPECT_EQ(found, -1);
    }
    // The rays did exercise hits, edge and vertex ties, and the copies.
    EXPECT_GT(hits, 3000);
    EXPECT_GT(ties, 500);
}

TEST(BvhTest, is_built_the_same_every_time) {
    std::mt19937_64 random(7);
    const std::vector<pt::Triangle> triangles = test_soup(random);
    const pt::Bvh a(triangles);
    const pt::Bvh b(triangles);
    EXPECT_EQ(a.node_count(), b.node_count());
    for (const pt::Ray& ray : test_rays(triangles, random)) {
        double ta = pt::Scene::kFarAway;
        double tb = pt::Scene::kFarAway;
        int ia = -1;
        int ib = -1;
        a.intersect(triangles, ray, ta, ia);
        b.intersect(triangles, ray, tb, ib);
        ASSERT_EQ(ia, ib);
        ASSERT_EQ(ta, tb);
    }
}

TEST(BvhTest, an_empty_hierarchy_finds_nothing) {
    const pt::Bvh bvh;
    EXPECT_TRUE(bvh.empty());
    double t = 5.0;
    int index = -1;
    bvh.intersect({}, along_z(0.0, 0.0, 0.0), t, index);
    EXPECT_EQ(index, -1);
    EXPECT_EQ(t, 5.0);
}

// A sphere, a cylinder's base cap and a triangle all exactly 5 ahead of a ray along z from the origin.
pt::Scene tied_scene() {
    pt::Scene scene;
    scene.spheres = {{1.0, {0.0, 0.0, 6.0}, {}, {}, pt::Material::diffuse}};
    scene.cylinders = {{{0.0, 0.0, 5.0}, {0.0, 0.0, 1.0}, 2.0, 1.0, {}, pt::Material::specular}};
    scene.triangles = {
        pt::make_triangle({-1.0, -1.0, 5.0}, {1.0, -1.0, 5.0}, {0.0, 1.0, 5.0}, {}, pt::Material::glass)};
    return scene;
}

TEST(SceneShapesTest, ties_go_to_spheres_then_cylinders_then_triangles) {
    pt::Scene scene = tied_scene();
    const pt::Ray ray = along_z(0.0, 0.0, 0.0);
    pt::Hit hit;
    ASSERT_TRUE(scene.intersect(ray, hit));
    EXPECT_EQ(hit.t, 5.0);
    EXPECT_EQ(hit.kind, pt::Shape::sphere);
    scene.spheres.clear();
    ASSERT_TRUE(scene.intersect(ray, hit));
    EXPECT_EQ(hit.t, 5.0);
    EXPECT_EQ(hit.kind, pt::Shape::cylinder);
    EXPECT_EQ(hit.part, pt::CylinderPart::base);
    scene.cylinders.clear();
    ASSERT_TRUE(scene.intersect(ray, hit));
    EXPECT_EQ(hit.t, 5.0);
    EXPECT_EQ(hit.kind, pt::Shape::triangle);
    EXPECT_EQ(hit.index, 0);
}

TEST(SceneShapesTest, of_equal_triangles_the_later_wins_with_and_without_the_hierarchy) {
    for (const std::size_t far_away : {std::size_t{0}, pt::Scene::kBvhMinTriangles + 8}) {
        pt::Scene scene = tied_scene();
        scene.spheres.clear();
        scene.cylinders.clear();
        for (std::size_t k = 0; k < far_away; ++k) {
            const double x = 100.0 + 3.0 * static_cast<double>(k);
            scene.triangles.push_back(pt::make_triangle({x, 0.0, 0.0}, {x + 1.0, 0.0, 0.0}, {x, 1.0, 0.0}, {},
                                                        pt::Material::diffuse));
        }
        scene.triangles.push_back(scene.triangles.front());  // an exact copy, last
        scene.build_bvh();
        EXPECT_EQ(scene.bvh.empty(), far_away == 0);
        pt::Hit hit;
        ASSERT_TRUE(scene.intersect(along_z(0.0, 0.0, 0.0), hit));
        EXPECT_EQ(hit.kind, pt::Shape::triangle);
        EXPECT_EQ(hit.index, static_cast<int>(scene.triangles.size()) - 1);
    }
}

TEST(SceneShapesTest, the_surface_gives_each_shapes_normal_colour_and_material) {
    const pt::Scene scene = tied_scene();
    const pt::SurfacePoint cap =
        scene.surface_at({5.0, 0, pt::Shape::cylinder, pt::CylinderPart::base}, {0, 0, 5});
    EXPECT_EQ(cap.normal, (Vec3{0.0, 0.0, -1.0}));
    EXPECT_EQ(cap.material, pt::Material::specular);
    EXPECT_EQ(cap.emission, (Vec3{}));
    const pt::SurfacePoint side =
        scene.surface_at({5.0, 0, pt::Shape::cylinder, pt::CylinderPart::side}, {0, 1, 6});
    EXPECT_EQ(side.normal, (Vec3{0.0, 1.0, 0.0}));
    const pt::SurfacePoint flat =
        scene.surface_at({5.0, 0, pt::Shape::triangle, pt::CylinderPart::side}, {0, 0, 5});
    EXPECT_EQ(flat.normal, (Vec3{0.0, 0.0, 1.0}));
    EXPECT_EQ(flat.material, pt::Material::glass);
}

std::string obj_error(const std::string& text, std::size_t most = 1000) {
    try {
        (void)pt::parse_obj_mesh(text, "m.obj", most);
    } catch (const pt::ObjMeshError& e) {
        return e.what();
    }
    return "";
}

TEST(ObjMeshTest, reads_vertices_and_faces_and_fans_polygons_into_triangles) {
    const pt::ObjMesh mesh = pt::parse_obj_mesh(
        "# a square and a triangle\nv 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nvn 0 0 1\nv 1 1 5\n"
        "g square\nf 1 2 3 4\nf 1//1 2//1 5//1\nf -5 -4 -1\n",
        "m.obj", 100);
    ASSERT_EQ(mesh.triangles.size(), 4u);
    // The square as two triangles of its corners, counter-clockwise like it (which diagonal is the
    // loader's choice), covering its area.
    double area = 0.0;
    for (std::size_t k = 0; k < 2; ++k) {
        const auto& [a, b, c] = mesh.triangles[k];
        for (const Vec3& v : {a, b, c}) {
            EXPECT_TRUE((v.x == 0.0 || v.x == 2.0) && (v.y == 0.0 || v.y == 2.0) && v.z == 0.0);
        }
        const Vec3 n = pt::cross(b - a, c - a);
        EXPECT_GT(n.z, 0.0);
        area += 0.5 * n.z;
    }
    EXPECT_EQ(area, 4.0);
    EXPECT_EQ(mesh.triangles[2][0], (Vec3{0.0, 0.0, 0.0}));
    EXPECT_EQ(mesh.triangles[2][1], (Vec3{2.0, 0.0, 0.0}));
    EXPECT_EQ(mesh.triangles[2][2], (Vec3{1.0, 1.0, 5.0}));
    EXPECT_EQ(mesh.triangles[3][0], (Vec3{0.0, 0.0, 0.0}));  // relative indices
    EXPECT_EQ(mesh.triangles[3][2], (Vec3{1.0, 1.0, 5.0}));
}

TEST(ObjMeshTest, bad_files_are_named_with_the_line_where_there_is_one) {
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n").rfind("'m.obj', line 4: ", 0), 0u);
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n").rfind("'m.obj', line 2: the vertex's y", 0),
              0u);
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n").rfind("'m.obj', line 3: the vertex's x", 0),
              0u);
    EXPECT_EQ(
        obj_error("v 0 0 0\nv 1 0 1e999\nv 0 1 0\nf 1 2 3\n").rfind("'m.obj', line 2: the vertex's z", 0),
        0u);
    EXPECT_EQ(obj_error("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
                  .rfind("'m.obj', line 1: the vertex's z is missing", 0),
              0u);
    EXPECT_NE(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").find("triangle 1 refers to a vertex"),
              std::string::npos);
    EXPECT_NE(obj_error("v 0 0 0\nv 1 0 0\nf 1 2\n").find("tinyobjloader"), std::string::npos);
    EXPECT_NE(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\n").find("holds no face"), std::string::npos);
    EXPECT_NE(obj_error("").find("holds no face"), std::string::npos);
    EXPECT_NE(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n", 1).find("more than the limit of 1"),
              std::string::npos);
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n", 2), "");
}

TEST(ObjMeshTest, only_regular_files_that_exist_are_read) {
    const auto error = [](const std::filesystem::path& path) {
        try {
            (void)pt::load_obj_mesh(path, "m.obj", 10);
        } catch (const pt::ObjMeshError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const pt_test::TempDir dir;
    EXPECT_EQ(error(dir.path() / "none.obj"), "'m.obj' cannot be read (no such file)");
    EXPECT_EQ(error(dir.path()), "'m.obj' is a directory, not an OBJ file");
    EXPECT_EQ(error("/dev/null"), "'m.obj' is not a regular file");
}

TEST(ObjMeshTest, a_mesh_in_a_scene_file_is_scaled_then_moved_and_read_beside_the_scene) {
    const pt_test::TempDir dir;
    std::ofstream(dir.path() / "quad.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    std::ofstream(dir.path() / "s.json")
        << R"({"spheres": [{"radius": 1, "position": [0, 50, 0], "emission": [1, 1, 1]}],
               "meshes": [{"file": "quad.obj", "scale": 2.5, "translate": [10, -1, 0.5],
                           "colour": [0.1, 0.2, 0.3], "material": "specular"}],
               "triangles": [{"vertices": [[0, 0, 0], [0, 0, 1], [1, 0, 0]]}]})";
    const pt::Scene scene = pt::load_scene(dir.path() / "s.json");
    ASSERT_EQ(scene.triangles.size(), 3u);
    // The scene's own triangles first, then the meshes'.
    EXPECT_EQ(scene.triangles[0].material, pt::Material::diffuse);
    // The unit square's corners (0 or 1) times 2.5 plus (10, -1, 0.5).
    for (std::size_t k = 1; k < 3; ++k) {
        const pt::Triangle& t = scene.triangles[k];
        for (const Vec3& v : {t.v0, t.v0 + t.edge1, t.v0 + t.edge2}) {
            EXPECT_TRUE((v.x == 10.0 || v.x == 12.5) && (v.y == -1.0 || v.y == 1.5) && v.z == 0.5)
                << v.x << "," << v.y << "," << v.z;
        }
        EXPECT_EQ(t.normal, (Vec3{0.0, 0.0, 1.0}));
        EXPECT_EQ(t.colour, (Vec3{0.1, 0.2, 0.3}));
        EXPECT_EQ(t.material, pt::Material::specular);
    }
    EXPECT_EQ(scene.triangles[1].v0, (Vec3{10.0, -1.0, 0.5}));
    EXPECT_TRUE(scene.bvh.empty());  // 3 triangles: tested one by one
}

}  // namespace
