# One build target per test label: wq_label_<label> builds every program behind the tests that carry
# <label>, so that a pass which runs `ctest -L <label>` (scripts/test-sanitizers) builds them by
# label rather than from a list kept by hand.
#
#   wq_label_targets(<label> <target>...)
#
# wq_discover_gtests (cmake/WqTestReports.cmake) calls it for the LABELS in its PROPERTIES; call it
# for a test added with add_test. A labelled test whose program is not built is caught by
# scripts/test-sanitizers all the same (every path of the build folder on its command line must
# exist), so a missing call fails that pass instead of leaving a suite out.
include_guard(GLOBAL)

function(wq_label_targets label)
  if(NOT TARGET wq_label_${label})
    add_custom_target(wq_label_${label})
  endif()
  if(ARGN)
    add_dependencies(wq_label_${label} ${ARGN})
  endif()
endfunction()
