# WQ_SANITIZE: build every target of the project with a sanitizer (scripts/test-sanitizers).
#
#   -DWQ_SANITIZE=address,undefined   AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer
#   -DWQ_SANITIZE=thread              ThreadSanitizer
#
# Included before any target is defined, so that libwq, the path tracer, the examples and the tests
# are all instrumented alike: a sanitizer sees only what was compiled with it. UBSan stops at its
# first report (-fno-sanitize-recover), as ASan does and as scripts/test-sanitizers makes TSan do
# (halt_on_error), so that ctest sees a failure and not a line in a log. Line tables (-g1) name the source lines in reports at little cost in build time.
#
# Tests that cannot run instrumented carry the ctest label "unsanitized_only" with a comment at the
# place they are registered saying why; scripts/test-sanitizers leaves them out with `ctest -LE`.
include_guard(GLOBAL)

set(WQ_SANITIZE "" CACHE STRING "Sanitizers for every target: empty, address,undefined, or thread")
set_property(CACHE WQ_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")

if(WQ_SANITIZE STREQUAL "")
  return()
endif()
if(NOT WQ_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
  message(FATAL_ERROR "WQ_SANITIZE='${WQ_SANITIZE}': expected address,undefined, address, undefined or thread")
endif()
if(WQ_BUILD_FUZZERS)
  message(FATAL_ERROR "WQ_SANITIZE and WQ_BUILD_FUZZERS both instrument every target: choose one")
endif()

add_compile_options(-fsanitize=${WQ_SANITIZE} -fno-omit-frame-pointer -g1)
if(WQ_SANITIZE MATCHES "undefined")
  add_compile_options(-fno-sanitize-recover=undefined)
endif()
add_link_options(-fsanitize=${WQ_SANITIZE})
# AddressSanitizer: every executable also gets tests/sanitizers/keep_shared_objects.cpp, which keeps
# Open MPI's components mapped until exit so that LeakSanitizer can name their frames (the file
# says why). Compiled here, at configure time, because it must reach executables only: as a target
# it would have to be linked into libwq too, and so into what libwq installs.
if(WQ_SANITIZE MATCHES "address")
  set(_wq_keep_src "${PROJECT_SOURCE_DIR}/tests/sanitizers/keep_shared_objects.cpp")
  set(_wq_keep_obj "${CMAKE_BINARY_DIR}/keep_shared_objects.o")
  execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -std=c++20 -O2 -fPIC -c "${_wq_keep_src}" -o "${_wq_keep_obj}"
                  RESULT_VARIABLE _wq_keep_rc ERROR_VARIABLE _wq_keep_err)
  if(NOT _wq_keep_rc EQUAL 0)
    message(FATAL_ERROR "WQ_SANITIZE: could not compile ${_wq_keep_src}: ${_wq_keep_err}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_wq_keep_src}")
  string(APPEND CMAKE_EXE_LINKER_FLAGS " ${_wq_keep_obj} -Wl,--export-dynamic-symbol=dlclose")
endif()
message(STATUS "wq: every target built with -fsanitize=${WQ_SANITIZE}")
