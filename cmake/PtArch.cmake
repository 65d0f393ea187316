# PT_ARCH: the one instruction-set level (an x86-64 psABI level, passed as -march) the renderer core is
# compiled for.
#
# "auto" (the default) picks the highest x86-64 psABI level the configuring machine runs: x86-64-v4
# (AVX-512), x86-64-v3 (AVX2), x86-64-v2 (SSE4.2) or x86-64 (SSE2), as GCC's __builtin_cpu_supports
# sees it (cmake/pt_arch_probe.cpp). The
# level is fixed at build time, never dispatched at run time, and the image does not depend on it:
# every level computes the same bits (tests/arch checks x86-64 against this build). Set it explicitly
# when the machines that run the program differ from the one that builds it, e.g. a login node with
# AVX-512 and compute nodes without: a binary built for a level its CPU lacks stops with "Illegal
# instruction" at start-up.

set(PT_ARCH "auto" CACHE STRING "Instruction-set level of the renderer core: auto, x86-64, x86-64-v2, x86-64-v3 or x86-64-v4")

function(pt_detect_x86_64_level out)
  set(level "x86-64")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND NOT CMAKE_CROSSCOMPILING)
    try_run(PT_ARCH_PROBE_RUN PT_ARCH_PROBE_COMPILE "${CMAKE_BINARY_DIR}/pt_arch_probe"
            "${CMAKE_CURRENT_LIST_DIR}/pt_arch_probe.cpp" RUN_OUTPUT_VARIABLE probe_output)
    if(PT_ARCH_PROBE_COMPILE AND PT_ARCH_PROBE_RUN EQUAL 0 AND probe_output MATCHES "^(x86-64(-v[234])?)")
      set(level "${CMAKE_MATCH_1}")
    else()
      message(WARNING "PT_ARCH=auto: could not probe the CPU; building the renderer for baseline x86-64")
    endif()
  endif()
  set(${out} "${level}" PARENT_SCOPE)
endfunction()

# Only the psABI levels: with a CPU name such as sandybridge (AVX without AVX2) the SIMD library's
# integer vectors would not match its double ones, which lanes.hpp relies on.
set(PT_ARCH_FLAGS "")
if(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  # Elsewhere (AArch64, ...) the compiler's default target; the bits are the same there too.
  set(PT_ARCH_RESOLVED "default")
  if(NOT PT_ARCH STREQUAL "auto")
    message(FATAL_ERROR "PT_ARCH=${PT_ARCH} names an x86-64 level, but this build targets ${CMAKE_SYSTEM_PROCESSOR}; use auto.")
  endif()
  message(STATUS "PT_ARCH=auto: not x86-64, the renderer core uses the compiler's default target")
elseif(PT_ARCH STREQUAL "auto")
  pt_detect_x86_64_level(PT_ARCH_RESOLVED)
  set(PT_ARCH_FLAGS "-march=${PT_ARCH_RESOLVED}")
  message(STATUS "PT_ARCH=auto: the renderer core is built for ${PT_ARCH_RESOLVED}, the highest level this machine runs")
elseif(PT_ARCH MATCHES "^x86-64(-v[234])?$")
  set(PT_ARCH_RESOLVED "${PT_ARCH}")
  set(PT_ARCH_FLAGS "-march=${PT_ARCH_RESOLVED}")
  message(STATUS "PT_ARCH: the renderer core is built for ${PT_ARCH_RESOLVED}")
else()
  message(FATAL_ERROR "PT_ARCH must be auto, x86-64, x86-64-v2, x86-64-v3 or x86-64-v4, not '${PT_ARCH}'.")
endif()
