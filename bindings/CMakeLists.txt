# libwq from other languages, each in a folder of its own (as ADIOS2 does): C (wq::c, <wq/wq.h>)
# always, Fortran (wq::fortran, `use wq`) when a Fortran compiler is found. Python is in python/.
# The pkg-config files' folders, relative to the prefix they are installed to (as for wq.pc).
foreach(dir LIBDIR INCLUDEDIR)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_${dir}}")
    set(WQ_PC_${dir} "${CMAKE_INSTALL_${dir}}")
  else()
    set(WQ_PC_${dir} "\${prefix}/${CMAKE_INSTALL_${dir}}")
  endif()
endforeach()
add_subdirectory(c)
if(WQ_FORTRAN_ENABLED)
  add_subdirectory(fortran)
endif()
