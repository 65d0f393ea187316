# wq-farm: a file of shell command lines run as one load-balanced MPI job, on libwq's public API
# only (docs/FARM.md). Installed with libwq.
find_package(Boost 1.74 REQUIRED COMPONENTS program_options mpi serialization)
find_package(Threads REQUIRED)
add_executable(wq-farm main.cpp farm_options.cpp task_list.cpp slot_transport.cpp task_runner.cpp joblog.cpp
                       control.cpp farm.cpp)
target_link_libraries(wq-farm PRIVATE wq::wq Boost::program_options Boost::mpi Boost::serialization
                                      Threads::Threads wq_warnings)
install(TARGETS wq-farm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
