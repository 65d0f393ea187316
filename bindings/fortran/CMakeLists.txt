# The Fortran module wq (wq.f90) over the C API, as the library wq_fortran and the target
# wq::fortran; its wq.mod installs under include/wq/fortran (give it to the compiler with -I).
find_package(MPI REQUIRED COMPONENTS Fortran)

add_library(wq_fortran wq.f90)
add_library(wq::fortran ALIAS wq_fortran)
set(WQ_FORTRAN_MODULE_DIR ${CMAKE_CURRENT_BINARY_DIR}/mod)
set_target_properties(wq_fortran PROPERTIES Fortran_MODULE_DIRECTORY ${WQ_FORTRAN_MODULE_DIR}
                                            EXPORT_NAME fortran POSITION_INDEPENDENT_CODE ON)
target_compile_options(wq_fortran PRIVATE -Wall -Wextra -std=f2018 $<$<BOOL:${WQ_WERROR}>:-Werror>)
target_include_directories(wq_fortran PUBLIC
  $<BUILD_INTERFACE:${WQ_FORTRAN_MODULE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/wq/fortran>)
target_link_libraries(wq_fortran PUBLIC wq_c MPI::MPI_Fortran)

install(FILES ${WQ_FORTRAN_MODULE_DIR}/wq.mod DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wq/fortran)
install(TARGETS wq_fortran EXPORT wqFortranTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# Debian's ompi-fort.pc lacks the folder of mpi_f08.mod, which `use wq` needs: name MPI's Fortran
# include folders, as found here, in wq-fortran.pc.
set(WQ_PC_MPI_FORTRAN_CFLAGS "")
foreach(dir ${MPI_Fortran_INCLUDE_DIRS})
  string(APPEND WQ_PC_MPI_FORTRAN_CFLAGS " -I${dir}")
endforeach()
install(CODE "
  set(WQ_PC_MPI_FORTRAN_CFLAGS [[${WQ_PC_MPI_FORTRAN_CFLAGS}]])
  set(PROJECT_DESCRIPTION [[${PROJECT_DESCRIPTION}]])
  set(PROJECT_VERSION [[${PROJECT_VERSION}]])
  set(WQ_PC_LIBDIR [[${WQ_PC_LIBDIR}]])
  set(WQ_PC_INCLUDEDIR [[${WQ_PC_INCLUDEDIR}]])
  configure_file([[${CMAKE_CURRENT_SOURCE_DIR}/wq-fortran.pc.in]] [[${CMAKE_CURRENT_BINARY_DIR}/wq-fortran.pc]] @ONLY)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wq-fortran.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(EXPORT wqFortranTargets NAMESPACE wq:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)
