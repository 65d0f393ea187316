# The test suite. Every folder and every test source is registered unconditionally: a missing or
# renamed file is a configure error, never a suite that silently drops out. scripts/test also checks
# every case that ran against tests/test-cases (scripts/check-test-cases), from the cases' own
# reports (cmake/WqTestReports.cmake).
find_package(GTest REQUIRED)
include(GoogleTest)
include(WqTestReports)  # wq_discover_gtests: every case writes its report
include(WqMpiTest)

# Instrumented, the tests' own code (GoogleTest's macros, the test bodies) compiles at -O1: a third
# faster to build than at -O3 (37 s against 24 s of CPU for trace_test.cpp under ASan here), and
# what it calls, libwq and the renderer core, keeps its -O3. Added after CMAKE_CXX_FLAGS_RELEASE on
# the command line, so it wins.
if(WQ_SANITIZE)
  add_compile_options(-O1)
endif()

add_subdirectory(support)
if(WQ_BUILD_PATHTRACER)
  add_subdirectory(pathtracer)
endif()
add_subdirectory(libwq)
add_subdirectory(bindings)
add_subdirectory(install)
add_subdirectory(farm)
if(WQ_BUILD_PYTHON)
  add_subdirectory(python)
endif()
