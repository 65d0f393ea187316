#pragma once

/// \file
/// Everything the renderer offers, for programs that want it all.

#include <pt/bvh.hpp>
#include <pt/camera.hpp>
#include <pt/checksum.hpp>
#include <pt/cylinder.hpp>
#include <pt/error.hpp>
#include <pt/framebuffer.hpp>
#include <pt/image_io.hpp>
#include <pt/integrator.hpp>
#include <pt/obj_mesh.hpp>
#include <pt/optics.hpp>
#include <pt/ray.hpp>
#include <pt/render.hpp>
#include <pt/sampler.hpp>
#include <pt/scene.hpp>
#include <pt/sphere.hpp>
#include <pt/triangle.hpp>
#include <pt/vec3.hpp>
