#include <cstdlib>

#include <pt/scene.hpp>

namespace pt {

void Scene::build_bvh() { bvh = triangles.size() > kBvhMinTriangles ? Bvh(triangles) : Bvh(); }

void Scene::intersect_shapes(const Ray& ray, Hit& hit) const {
    for (int i = static_cast<int>(cylinders.size()); i-- > 0;) {
        const CylinderHit c = cylinders[static_cast<std::size_t>(i)].intersect(ray);
        if (c.t != 0.0 && c.t < hit.t) {
            hit = {c.t, i, Shape::cylinder, c.part};
        }
    }
    double nearest = hit.t;
    int index = -1;
    if (!bvh.empty()) {
        if (bvh.size() != triangles.size()) {
            std::abort();  // triangles changed after build_bvh(): a bug
        }
        bvh.intersect(triangles, ray, nearest, index);
    } else {
        for (int i = static_cast<int>(triangles.size()); i-- > 0;) {
            const double t = triangles[static_cast<std::size_t>(i)].intersect(ray);
            if (t != 0.0 && t < nearest) {
                nearest = t;
                index = i;
            }
        }
    }
    if (index >= 0) {
        hit = {nearest, index, Shape::triangle, CylinderPart::side};
    }
}

SurfacePoint Scene::shape_surface_at(const Hit& hit, const Vec3& x) const {
    const auto i = static_cast<std::size_t>(hit.index);
    if (hit.kind == Shape::cylinder) {
        const Cylinder& c = cylinders[i];
        return {c.normal_at(x, hit.part), {}, c.colour, c.material};
    }
    const Triangle& t = triangles[i];
    return {t.normal, {}, t.colour, t.material};
}

Scene cornell_box() {
    // The walls are huge spheres whose surfaces are nearly flat inside the box; smallpt's values.
    constexpr double kWall = 1e5;
    constexpr Vec3 kBlack{0.0, 0.0, 0.0};
    constexpr Vec3 kWhite{0.75, 0.75, 0.75};
    constexpr Vec3 kNearlyOne{0.999, 0.999, 0.999};

    Scene scene;
    scene.spheres = {
        {kWall, {kWall + 1.0, 40.8, 81.6}, kBlack, {0.75, 0.25, 0.25}, Material::diffuse},    // left
        {kWall, {-kWall + 99.0, 40.8, 81.6}, kBlack, {0.25, 0.25, 0.75}, Material::diffuse},  // right
        {kWall, {50.0, 40.8, kWall}, kBlack, kWhite, Material::diffuse},                      // back
        {kWall, {50.0, 40.8, -kWall + 170.0}, kBlack, kBlack, Material::diffuse},             // front
        {kWall, {50.0, kWall, 81.6}, kBlack, kWhite, Material::diffuse},                      // bottom
        {kWall, {50.0, -kWall + 81.6, 81.6}, kBlack, kWhite, Material::diffuse},              // top
        {16.5, {27.0, 16.5, 47.0}, kBlack, kNearlyOne, Material::specular},                   // mirror
        {16.5, {73.0, 16.5, 78.0}, kBlack, kNearlyOne, Material::glass},                      // glass
        {600.0, {50.0, 681.6 - 0.27, 81.6}, {12.0, 12.0, 12.0}, kBlack, Material::diffuse},   // light
    };
    scene.camera = {{50.0, 52.0, 295.6}, normalize(Vec3{0.0, -0.042612, -1.0})};
    return scene;
}

}  // namespace pt
