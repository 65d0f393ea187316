# The installed package: install libwq into a folder of the build tree, then configure, build and run
# a separate consumer project against it (as fmt's find-package-test does).
set(WQ_TEST_PREFIX ${CMAKE_BINARY_DIR}/install-test)
add_test(NAME install_package
         COMMAND ${CMAKE_COMMAND} --install ${CMAKE_BINARY_DIR} --prefix ${WQ_TEST_PREFIX} --component Unspecified)
set_tests_properties(install_package PROPERTIES FIXTURES_SETUP wq_installed)

add_test(NAME find_package_consumer
         COMMAND ${CMAKE_CTEST_COMMAND}
           --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer
           --build-generator ${CMAKE_GENERATOR}
           --build-makeprogram ${CMAKE_MAKE_PROGRAM}
           --build-options -DCMAKE_PREFIX_PATH=${WQ_TEST_PREFIX} -DCMAKE_BUILD_TYPE=Release
                           -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
           --test-command ${CMAKE_CURRENT_BINARY_DIR}/consumer/wq_consumer)
set_tests_properties(find_package_consumer PROPERTIES FIXTURES_REQUIRED wq_installed TIMEOUT 300
                     ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")

# The installed pkg-config file: the same install, then a program built with
# `c++ ... $(pkg-config --cflags --libs wq)` alone and run on 2 ranks (pkg_config_consumer.sh).
find_package(PkgConfig REQUIRED)
set(wq_pc_timeout_flags "")
if(WQ_MPIEXEC_IS_OPEN_MPI)
  set(wq_pc_timeout_flags --timeout 100)  # ends a hung job before ctest's 300 s do
endif()
add_test(NAME pkg_config_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_consumer.sh
                 ${PKG_CONFIG_EXECUTABLE} ${WQ_TEST_PREFIX} ${CMAKE_INSTALL_LIBDIR} ${PROJECT_VERSION}
                 ${CMAKE_CXX_COMPILER} ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_consumer.cpp
                 ${CMAKE_CURRENT_BINARY_DIR}/pkg_config_consumer
                 -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                    ${wq_pc_timeout_flags})
set_tests_properties(pkg_config_consumer PROPERTIES FIXTURES_REQUIRED wq_installed TIMEOUT 300 PROCESSORS 2
                     LABELS "mpi;np2" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")

# The installed Python module: where python3 finds it for the prefix, and working from there
# (python_module_installed.sh), on 2 ranks.
if(WQ_BUILD_PYTHON)
  add_test(NAME python_module_installed
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_module_installed.sh
                   ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR} ${CMAKE_BINARY_DIR}/install-test-python ${Python_EXECUTABLE}
                   -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                      ${wq_pc_timeout_flags})
  set_tests_properties(python_module_installed PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS "mpi;np2;python"
                       ENVIRONMENT "OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1;${WQ_MPI_TEST_ENVIRONMENT}")
endif()

# Not under the sanitizers (cmake/WqSanitizers.cmake): the consumers are separate projects, built
# without the sanitizer runtime that an instrumented libwq needs at link time.
set_property(TEST install_package find_package_consumer pkg_config_consumer APPEND PROPERTY LABELS unsanitized_only)

# The C API and the Fortran module from the installed package: a C and a Fortran program through
# find_package(wq) (wq::c, wq::fortran), and the same two through pkg-config's wq-c and wq-fortran,
# each run on 2 ranks.
if(WQ_FORTRAN_ENABLED)
  set(wq_bindings_launcher ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                           ${wq_pc_timeout_flags})
  add_test(NAME find_package_consumer_c
           COMMAND ${CMAKE_CTEST_COMMAND}
             --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer_bindings ${CMAKE_CURRENT_BINARY_DIR}/consumer_bindings
             --build-generator ${CMAKE_GENERATOR}
             --build-makeprogram ${CMAKE_MAKE_PROGRAM}
             --build-options -DCMAKE_PREFIX_PATH=${WQ_TEST_PREFIX} -DCMAKE_BUILD_TYPE=Release
                             -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_Fortran_COMPILER=${CMAKE_Fortran_COMPILER}
             --test-command ${wq_bindings_launcher} ${CMAKE_CURRENT_BINARY_DIR}/consumer_bindings/wq_c_consumer)
  set_tests_properties(find_package_consumer_c PROPERTIES FIXTURES_REQUIRED wq_installed FIXTURES_SETUP
                       wq_bindings_consumer TIMEOUT 300 PROCESSORS 2 LABELS "mpi;np2"
                       PASS_REGULAR_EXPRESSION "c: ranks 2 sum 332833500" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
  add_test(NAME find_package_consumer_fortran
           COMMAND ${wq_bindings_launcher} ${CMAKE_CURRENT_BINARY_DIR}/consumer_bindings/wq_fortran_consumer)
  set_tests_properties(find_package_consumer_fortran PROPERTIES FIXTURES_REQUIRED wq_bindings_consumer
                       TIMEOUT 120 PROCESSORS 2 LABELS "mpi;np2"
                       PASS_REGULAR_EXPRESSION "fortran: ranks 2 sum 333833500" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
  add_test(NAME pkg_config_consumer_bindings
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pkg_config_bindings.sh
                   ${PKG_CONFIG_EXECUTABLE} ${WQ_TEST_PREFIX} ${CMAKE_INSTALL_LIBDIR} ${PROJECT_VERSION}
                   ${CMAKE_C_COMPILER} ${CMAKE_Fortran_COMPILER} ${CMAKE_CURRENT_SOURCE_DIR}/consumer_bindings
                   ${CMAKE_CURRENT_BINARY_DIR}/pkg_config_bindings -- ${wq_bindings_launcher})
  set_tests_properties(pkg_config_consumer_bindings PROPERTIES FIXTURES_REQUIRED wq_installed TIMEOUT 300
                       PROCESSORS 2 LABELS "mpi;np2" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
  set_property(TEST find_package_consumer_c find_package_consumer_fortran pkg_config_consumer_bindings
               APPEND PROPERTY LABELS unsanitized_only)
endif()
