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

# The renderer core (pt), its libwq part (pt_wq) and the program, for one instruction-set level:
# pt_add_renderer(SUFFIX FLAGS) makes pt${SUFFIX}, pt_wq${SUFFIX} and pathtracer${SUFFIX}, compiled
# with FLAGS (-march=...). The plain build has one (no suffix); PT_ARCH_VARIANTS adds more.
set(PT_CORE_SOURCES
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
set(PT_APP_SOURCES app/main.cpp app/options.cpp app/stats_json.cpp app/observability.cpp app/progress.cpp
                   app/output_pattern.cpp app/frame_writer.cpp app/video.cpp)

# Instrumented (WQ_SANITIZE), the sources that only read and write files and options (the scene and
# OBJ parsers, the command line, the --stats JSON, the ffmpeg driver) compile at -O0: they are the
# slowest of the renderer to compile under ASan+UBSan at -O3 (135 CPU-s of the pass's 840 for these
# five, 56 at -O0, measured), and their run time in the tests (small files, a few options) does not
# show. Instrumentation is the same at every level. The renderer's kernels keep -O3: the tests
# render with them, instrumented.
if(WQ_SANITIZE)
  set_source_files_properties(src/scene_file.cpp src/obj_mesh.cpp app/options.cpp app/stats_json.cpp app/video.cpp
                              PROPERTIES COMPILE_OPTIONS -O0)
endif()

function(pt_add_renderer suffix arch_flags)
  set(core pt${suffix})
  add_library(${core} STATIC ${PT_CORE_SOURCES})
  target_compile_features(${core} PUBLIC cxx_std_20)
  target_include_directories(${core} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  # Third-party headers as system headers: their warnings are not ours. sampler.hpp includes philox.h.
  target_include_directories(${core} SYSTEM PUBLIC ${PT_RANDOM123_INCLUDE_DIR} PRIVATE ${PT_XXHASH_INCLUDE_DIR})
  # Bit-identical images across compilers and machines: never fuse a*b+c into one FMA (GCC would on
  # targets that have FMA); -ffast-math is likewise forbidden. -fno-math-errno changes no value: it
  # only lets sqrt compile to the bare instruction, without a branch to set errno for negative input.
  # PUBLIC, because the intersection, camera and sampler code is inline in the headers and must
  # compute the same bits in every program that uses it.
  target_compile_options(${core} PUBLIC -ffp-contract=off -fno-math-errno ${arch_flags})
  target_link_libraries(${core} PRIVATE $<BUILD_INTERFACE:wq_warnings> OpenMP::OpenMP_CXX PNG::PNG
                                        nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader_double)

  # pt_wq: rendering over MPI ranks with libwq (the only part of the path tracer that knows libwq).
  add_library(pt_wq${suffix} STATIC app/distributed.cpp)
  target_include_directories(pt_wq${suffix} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app)
  target_link_libraries(pt_wq${suffix} PUBLIC ${core} wq::wq PRIVATE OpenMP::OpenMP_CXX $<BUILD_INTERFACE:wq_warnings>)

  add_executable(pathtracer${suffix} ${PT_APP_SOURCES})
  target_link_libraries(pathtracer${suffix} PRIVATE pt_wq${suffix} ${core} wq::wq nlohmann_json::nlohmann_json
                                                    Boost::program_options OpenMP::OpenMP_CXX $<BUILD_INTERFACE:wq_warnings>)
  if(TARGET wq_sim)  # --strategy auto simulates with wq::sim where SimGrid was found
    target_link_libraries(pathtracer${suffix} PRIVATE wq::sim)
    target_compile_definitions(pathtracer${suffix} PRIVATE PT_WITH_SIM=1)
  endif()
endfunction()

# One instruction-set level per build, never chosen at run time (cmake/PtArch.cmake): the packet
# integrator's SIMD width (lanes.hpp) follows it, the image's bits do not.
include(PtArch)
set(PT_ARCH_RESOLVED "${PT_ARCH_RESOLVED}" PARENT_SCOPE)  # for tests/pathtracer
pt_add_renderer("" "${PT_ARCH_FLAGS}")
add_library(pt::pt ALIAS pt)

# The same program at lower x86-64 levels, for the test that the bits do not depend on the level
# (tests/arch/same_bits_at_baseline.sh): baseline x86-64 (SSE2, 2 doubles per vector) and, below a
# v4 build (8), v3 (AVX2, 4). They link the build's own libwq, which no -march touches, so the test
# compiles only the renderer again, within the build. Off where the build itself is baseline x86-64
# or not x86-64, and in the sanitizer passes (the test is not run there).
set(_pt_variants "")
if(WQ_BUILD_TESTS AND NOT WQ_SANITIZE AND PT_ARCH_RESOLVED MATCHES "^x86-64-v[234]$")
  set(_pt_variants "x86-64")
  if(PT_ARCH_RESOLVED STREQUAL "x86-64-v4")
    list(APPEND _pt_variants "x86-64-v3")
  endif()
endif()
# -DPT_ARCH_VARIANTS="x86-64;x86-64-v2" chooses others; -DPT_ARCH_VARIANTS= none.
if(NOT DEFINED PT_ARCH_VARIANTS)
  set(PT_ARCH_VARIANTS "${_pt_variants}")
endif()
set(PT_ARCH_VARIANT_EXES "")
foreach(level IN LISTS PT_ARCH_VARIANTS)
  if(NOT level MATCHES "^x86-64(-v[234])?$")
    message(FATAL_ERROR "PT_ARCH_VARIANTS: '${level}' is not x86-64, x86-64-v2, x86-64-v3 or x86-64-v4")
  endif()
  pt_add_renderer("_${level}" "-march=${level}")
  # Built only for the test, and compiled as unity builds (WQ_UNITY_BUILD, CMakeLists.txt): the same
  # code at the same flags, in half the compile time.
  set_target_properties(pt_${level} pt_wq_${level} pathtracer_${level} PROPERTIES UNITY_BUILD ${WQ_UNITY_BUILD})
  list(APPEND PT_ARCH_VARIANT_EXES "${level}=$<TARGET_FILE:pathtracer_${level}>")
endforeach()
set(PT_ARCH_VARIANT_EXES "${PT_ARCH_VARIANT_EXES}" PARENT_SCOPE)  # for tests/pathtracer
