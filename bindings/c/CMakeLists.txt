# libwq's C API: <wq/wq.h> (C11, opaque handles, status codes) over wq::Loop, as the library wq_c
# and the target wq::c; installed with the headers, the CMake package and pkg-config's wq-c.
find_package(MPI REQUIRED COMPONENTS C CXX)

add_library(wq_c src/wq_c.cpp)
add_library(wq::c ALIAS wq_c)
target_include_directories(wq_c PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The C++ runtime is named for the C and Fortran programs that link the static libraries with
# their own compiler driver, which does not add it.
target_link_libraries(wq_c PUBLIC MPI::MPI_C PRIVATE wq::wq $<BUILD_INTERFACE:wq_warnings> INTERFACE stdc++ m)
# <mpi.h> from C++ would pull in the MPI C++ bindings (libmpi_cxx), which C and Fortran programs do not link.
target_compile_definitions(wq_c PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
set_target_properties(wq_c PROPERTIES EXPORT_NAME c POSITION_INDEPENDENT_CODE ON)

install(FILES include/wq/wq.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wq)
install(TARGETS wq_c EXPORT wqCTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# pkg-config's wq-c, configured at install time like libwq's wq.pc (libwq/CMakeLists.txt says why).
install(CODE "
  set(PROJECT_DESCRIPTION [[${PROJECT_DESCRIPTION}]])
  set(PROJECT_VERSION [[${PROJECT_VERSION}]])
  set(WQ_PC_LIBDIR [[${WQ_PC_LIBDIR}]])
  set(WQ_PC_INCLUDEDIR [[${WQ_PC_INCLUDEDIR}]])
  configure_file([[${CMAKE_CURRENT_SOURCE_DIR}/wq-c.pc.in]] [[${CMAKE_CURRENT_BINARY_DIR}/wq-c.pc]] @ONLY)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wq-c.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(EXPORT wqCTargets NAMESPACE wq:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)
