# pt: the renderer core (no MPI, no libwq) and the pathtracer program built on it.

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PNG REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
# Scene files (src/scene_file.cpp) and the program's --stats JSON.
find_package(nlohmann_json 3 REQUIRED)
# Header-only dependencies: Random123 (Philox) and xxHash (used with XXH_INLINE_ALL).
find_path(PT_RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_path(PT_XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
# Triangle meshes from Wavefront OBJ files (src/obj_mesh.cpp); the double-precision build of the library.
find_package(tinyobjloader CONFIG REQUIRED)

add_library(pt STATIC
  src/bvh.cpp
  src/checksum.cpp
  src/framebuffer.cpp
  src/image_io.cpp
  src/integrator.cpp
  src/packet_integrator.cpp
  src/light_sampling.cpp
  src/motion.cpp
  src/nee_integrator.cpp
  src/obj_mesh.cpp
  src/pfm_io.cpp
  src/png_writer.cpp
  src/ppm_writer.cpp
  src/render.cpp
  src/scene.cpp
  src/scene_file.cpp)
add_library(pt::pt ALIAS pt)
target_compile_features(pt PUBLIC cxx_std_20)
target_include_directories(pt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Third-party headers as system headers: their warnings are not ours. sampler.hpp includes philox.h.
target_include_directories(pt SYSTEM PUBLIC ${PT_RANDOM123_INCLUDE_DIR} PRIVATE ${PT_XXHASH_INCLUDE_DIR})
# Bit-identical images across compilers and machines: never fuse a*b+c into one FMA (GCC would on
# targets that have FMA); -ffast-math is likewise forbidden. -fno-math-errno changes no value: it
# only lets sqrt compile to the bare instruction, without a branch to set errno for negative input.
# PUBLIC, because the intersection, camera and sampler code is inline in the headers and must
# compute the same bits in every program that uses it.
target_compile_options(pt PUBLIC -ffp-contract=off -fno-math-errno)

# One instruction-set level per build, never chosen at run time (cmake/PtArch.cmake): the packet
# integrator's SIMD width (lanes.hpp) follows it, the image's bits do not.
include(PtArch)
target_compile_options(pt PUBLIC ${PT_ARCH_FLAGS})
set(PT_ARCH_RESOLVED "${PT_ARCH_RESOLVED}" PARENT_SCOPE)  # for tests/pathtracer
target_link_libraries(pt PRIVATE $<BUILD_INTERFACE:wq_warnings> OpenMP::OpenMP_CXX PNG::PNG nlohmann_json::nlohmann_json
                                 tinyobjloader::tinyobjloader_double)

# pt_wq: rendering over MPI ranks with libwq (the only part of the path tracer that knows libwq).
add_library(pt_wq STATIC app/distributed.cpp)
target_include_directories(pt_wq PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app)
target_link_libraries(pt_wq PUBLIC pt::pt wq::wq PRIVATE OpenMP::OpenMP_CXX $<BUILD_INTERFACE:wq_warnings>)

add_executable(pathtracer app/main.cpp app/options.cpp app/stats_json.cpp app/observability.cpp app/progress.cpp
                          app/output_pattern.cpp app/frame_writer.cpp app/video.cpp)
target_link_libraries(pathtracer PRIVATE pt_wq pt::pt wq::wq nlohmann_json::nlohmann_json Boost::program_options OpenMP::OpenMP_CXX
                                         $<BUILD_INTERFACE:wq_warnings>)
