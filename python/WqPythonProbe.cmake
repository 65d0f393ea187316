# Whether the Python module wq can be built, for the default of WQ_BUILD_PYTHON. Needs, for one
# interpreter: Python's development files, pybind11's CMake package (find_package(pybind11 CONFIG))
# and mpi4py with its C headers. Sets
#   WQ_PYTHON_FOUND        ON if all are there, else OFF (with a STATUS message saying what is missing)
#   WQ_PYTHON_MISSING      what is missing, for python/CMakeLists.txt's error when WQ_BUILD_PYTHON=ON
#   WQ_MPI4PY_INCLUDE_DIR  mpi4py.get_include()
# The interpreter is /usr/bin/python3 where there is one (-DPython_EXECUTABLE=... for another):
# Debian's python3-mpi4py serves only that one, and the python3 first on PATH may be another
# (docs: /work/shared/PLATFORM.md, "Python").
include_guard(GLOBAL)

set(WQ_PYTHON_FOUND OFF)
set(WQ_PYTHON_MISSING "")
if(DEFINED WQ_BUILD_PYTHON AND NOT WQ_BUILD_PYTHON)
  return()  # switched off: look for nothing
endif()

if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module wq is built for")
endif()
find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  set(WQ_PYTHON_MISSING "Python's development files (python3-dev) were not found")
else()
  set(PYBIND11_FINDPYTHON ON)  # use the Python found above
  find_package(pybind11 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    set(WQ_PYTHON_MISSING "pybind11 (pybind11-dev) was not found")
  else()
    execute_process(COMMAND "${Python_EXECUTABLE}" -c "import mpi4py; print(mpi4py.get_include())"
                    OUTPUT_VARIABLE WQ_MPI4PY_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE
                    RESULT_VARIABLE _wq_mpi4py_rc ERROR_QUIET)
    if(NOT _wq_mpi4py_rc EQUAL 0 OR NOT EXISTS "${WQ_MPI4PY_INCLUDE_DIR}/mpi4py/mpi4py.h")
      set(WQ_PYTHON_MISSING "${Python_EXECUTABLE} cannot import mpi4py (python3-mpi4py)")
    else()
      set(WQ_PYTHON_FOUND ON)
    endif()
  endif()
endif()
if(NOT WQ_PYTHON_FOUND)
  message(STATUS "Python module wq: off by default, ${WQ_PYTHON_MISSING}")
endif()
