# The Python module wq (wq_module.cpp): libwq's map, map_to and for_each over mpi4py communicators.
# Built into ${CMAKE_BINARY_DIR}/python (the tests' PYTHONPATH); installed into
# <prefix>/${WQ_PYTHON_INSTALL_DIR}, which /usr/bin/python3 searches for the prefixes /usr and
# /usr/local (Debian's site-packages layout); for another prefix, add that folder to PYTHONPATH.
if(NOT WQ_PYTHON_FOUND)
  message(FATAL_ERROR "WQ_BUILD_PYTHON is ON but ${WQ_PYTHON_MISSING}")
endif()
find_package(MPI REQUIRED COMPONENTS CXX)

# NO_EXTRAS: no LTO or stripping, which the module's one source does not need.
pybind11_add_module(wq_python MODULE NO_EXTRAS wq_module.cpp)
set_target_properties(wq_python PROPERTIES OUTPUT_NAME wq LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(wq_python SYSTEM PRIVATE ${WQ_MPI4PY_INCLUDE_DIR})
target_link_libraries(wq_python PRIVATE wq::wq MPI::MPI_CXX wq_warnings)

set(WQ_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the Python module wq is installed, relative to the prefix")
install(TARGETS wq_python LIBRARY DESTINATION ${WQ_PYTHON_INSTALL_DIR} COMPONENT python)
