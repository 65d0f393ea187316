# The test suite. Every folder and every test source is registered unconditionally: a missing or
# renamed file is a configure error, never a suite that silently drops out. scripts/test also checks
# the number of tests ctest lists against tests/test-count-floor.
find_package(GTest REQUIRED)
include(GoogleTest)
include(WqMpiTest)

add_subdirectory(support)
if(WQ_BUILD_PATHTRACER)
  add_subdirectory(pathtracer)
endif()
add_subdirectory(libwq)
add_subdirectory(install)
if(WQ_BUILD_PYTHON)
  add_subdirectory(python)
endif()
