include(GNUInstallDirs)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Boost 1.74 REQUIRED COMPONENTS mpi serialization context)
find_package(Threads REQUIRED)

add_library(wq
  src/core/auto_strategy.cpp
  src/core/broadcast.cpp
  src/core/clock.cpp
  src/core/engine.cpp
  src/core/coordinator.cpp
  src/core/worker.cpp
  src/core/handshake.cpp
  src/core/journal.cpp
  src/core/left_behind.cpp
  src/core/messages.cpp
  src/core/relay.cpp
  src/core/reissue_book.cpp
  src/core/result_encoding.cpp
  src/core/session_transport.cpp
  src/core/options.cpp
  src/core/testing.cpp
  src/core/trace.cpp
  src/loop/loop.cpp
  src/transport/inprocess_transport.cpp
  src/transport/mpi_transport.cpp
  src/transport/mpi_threading.cpp
  src/strategy/registry.cpp
  src/strategy/static_block.cpp
  src/strategy/static_cyclic.cpp
  src/strategy/random.cpp
  src/strategy/master_worker.cpp
  src/strategy/group_master.cpp
  src/strategy/work_stealing.cpp
  src/strategy/adaptive.cpp
  src/chunk/make_chunk_policy.cpp
  src/chunk/ss.cpp
  src/chunk/fixed.cpp
  src/chunk/gss.cpp
  src/chunk/tss.cpp
  src/chunk/fac2.cpp
  src/chunk/wf.cpp
  src/chunk/awf.cpp
  src/chunk/awf_time_step.cpp
  src/chunk/mfsc.cpp
  src/chunk/af.cpp
)
add_library(wq::wq ALIAS wq)
# xxHash, header-only (XXH_INLINE_ALL), for the resume journal's checksums: nothing to link, so
# consumers of the installed library need nothing of it.
find_path(WQ_XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
target_include_directories(wq SYSTEM PRIVATE $<BUILD_INTERFACE:${WQ_XXHASH_INCLUDE_DIR}>)
target_compile_features(wq PUBLIC cxx_std_20)
target_include_directories(wq PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(wq
  PUBLIC MPI::MPI_CXX Boost::mpi Boost::serialization Threads::Threads
  # wq::Loop's fiber (src/loop/); private, but a static libwq passes it on to its users' link
  PRIVATE Boost::context
  PRIVATE $<BUILD_INTERFACE:wq_warnings>)
set_target_properties(wq PROPERTIES EXPORT_NAME wq POSITION_INDEPENDENT_CODE ON UNITY_BUILD ${WQ_UNITY_BUILD})

# Installation: headers, the library, and a CMake package so that find_package(wq) gives wq::wq.
include(CMakePackageConfigHelpers)
if(WQ_SIMGRID_ENABLED)
  install(DIRECTORY include/wq DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
else()  # the SimGrid transport's header is of no use without wq::sim
  install(DIRECTORY include/wq DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN sim_transport.hpp EXCLUDE PATTERN sim_choose.hpp EXCLUDE)
endif()
install(TARGETS wq EXPORT wqTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT wqTargets NAMESPACE wq:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/wqConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/wqConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/wqConfigVersion.cmake COMPATIBILITY SameMinorVersion)

# wq::sim: the SimGrid transport (wq/sim_transport.hpp), a library of its own so that libwq needs no
# SimGrid; installed with an export set of its own, which wqConfig.cmake loads if SimGrid is found.
if(WQ_SIMGRID_ENABLED)
  add_library(wq_sim
    src/sim/platform.cpp
    src/sim/choose.cpp
    src/sim/run.cpp
    src/sim/sim_transport.cpp
    src/sim/stalls.cpp
    src/sim/world.cpp)
  add_library(wq::sim ALIAS wq_sim)
  target_link_libraries(wq_sim PUBLIC wq PkgConfig::SIMGRID PRIVATE $<BUILD_INTERFACE:wq_warnings>)
  set_target_properties(wq_sim PROPERTIES EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON UNITY_BUILD ${WQ_UNITY_BUILD})
  install(TARGETS wq_sim EXPORT wqSimTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT wqSimTargets NAMESPACE wq:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)
endif()
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wqConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/wqConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wq)

# And a pkg-config file, wq.pc, configured at install time: its prefix is then the folder installed
# to, also under `cmake --install --prefix`, which a configure-time CMAKE_INSTALL_PREFIX would miss.
foreach(dir LIBDIR INCLUDEDIR)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_${dir}}")
    set(WQ_PC_${dir} "${CMAKE_INSTALL_${dir}}")
  else()
    set(WQ_PC_${dir} "\${prefix}/${CMAKE_INSTALL_${dir}}")
  endif()
endforeach()
install(CODE "
  set(PROJECT_DESCRIPTION [[${PROJECT_DESCRIPTION}]])
  set(PROJECT_VERSION [[${PROJECT_VERSION}]])
  set(WQ_PC_LIBDIR [[${WQ_PC_LIBDIR}]])
  set(WQ_PC_INCLUDEDIR [[${WQ_PC_INCLUDEDIR}]])
  configure_file([[${CMAKE_CURRENT_SOURCE_DIR}/wq.pc.in]] [[${CMAKE_CURRENT_BINARY_DIR}/wq.pc]] @ONLY)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wq.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
