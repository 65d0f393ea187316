find_package(benchmark REQUIRED)

if(WQ_BUILD_PATHTRACER)
  add_subdirectory(pathtracer)
endif()
add_subdirectory(libwq)
