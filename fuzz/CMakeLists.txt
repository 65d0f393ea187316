# libFuzzer targets (WQ_BUILD_FUZZERS; scripts/fuzz builds and runs them). Each feeds its input to one
# parser or decoder and catches only the errors that parser promises for bad input; anything else
# that escapes, and every crash, sanitizer report or leak, is a finding. The top-level CMakeLists.txt
# has already instrumented every target of the build for them.

find_package(Boost 1.74 REQUIRED COMPONENTS program_options serialization)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_path(WQ_FUZZ_XXHASH_INCLUDE_DIR xxhash.h REQUIRED)

# All the targets, so that scripts/fuzz builds them and nothing else of the build.
add_custom_target(wq_fuzzers)

function(wq_add_fuzzer name)
  add_executable(${name}_fuzz ${name}_fuzz.cpp ${ARGN})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name}_fuzz PRIVATE wq_warnings)
  add_dependencies(wq_fuzzers ${name}_fuzz)
endfunction()

# The path tracer's command line (pt::app::parse_options), one argv word per line of input.
wq_add_fuzzer(options ${PROJECT_SOURCE_DIR}/pathtracer/app/options.cpp ${PROJECT_SOURCE_DIR}/pathtracer/app/output_pattern.cpp)
target_include_directories(options_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/pathtracer/app)
target_link_libraries(options_fuzz PRIVATE pt::pt wq::wq Boost::program_options OpenMP::OpenMP_CXX)

# Chunk-policy specifications (wq::make_chunk_policy), and the policy made run over a few items.
wq_add_fuzzer(chunk_policy)
target_link_libraries(chunk_policy_fuzz PRIVATE wq::wq)

# Every decoder of a wire message (messages.hpp, codec.hpp, item_map.hpp, expand.hpp).
wq_add_fuzzer(wire)
target_include_directories(wire_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)
target_link_libraries(wire_fuzz PRIVATE wq::wq)

# The resume journal's reader (parse_journal in journal.cpp).
wq_add_fuzzer(journal)
target_include_directories(journal_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)
target_include_directories(journal_fuzz SYSTEM PRIVATE ${WQ_FUZZ_XXHASH_INCLUDE_DIR})
target_link_libraries(journal_fuzz PRIVATE wq::wq)

# Scene files (pt::parse_scene).
wq_add_fuzzer(scene)
target_link_libraries(scene_fuzz PRIVATE pt::pt)
