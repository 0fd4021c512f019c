# Fuzz targets of the parsers of outside input (see README.md). The targets themselves are a
# library, replayed by the ordinary test suite over the regression inputs (fuzz_tests); with
# -DDPSLAM_BUILD_FUZZERS=ON (clang), one libFuzzer program per target: fuzz_<name>.
file(GLOB DPSLAM_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/*.cpp)
add_library(dpslam_fuzz_targets ${DPSLAM_FUZZ_SOURCES} FuzzSupport.cpp)
target_link_libraries(dpslam_fuzz_targets PUBLIC dpslam_app PRIVATE dpslam_warnings)

if(DPSLAM_BUILD_FUZZERS)
  foreach(name carmen dpslam_log rawlog detect tum relations config set experiment)
    add_executable(fuzz_${name} libfuzzer_main.cpp)
    target_compile_definitions(fuzz_${name} PRIVATE DPSLAM_FUZZ_TARGET="${name}")
    target_link_libraries(fuzz_${name} PRIVATE dpslam_fuzz_targets dpslam_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
