# A C and a Fortran program that use an installed libwq the way a user's would: find_package(wq),
# then wq::c and wq::fortran only.
cmake_minimum_required(VERSION 3.25)
project(wq_bindings_consumer LANGUAGES C Fortran)
find_package(wq 0.1 CONFIG REQUIRED)
add_executable(wq_c_consumer consumer.c)
target_link_libraries(wq_c_consumer PRIVATE wq::c)
add_executable(wq_fortran_consumer consumer.f90)
target_link_libraries(wq_fortran_consumer PRIVATE wq::fortran)
