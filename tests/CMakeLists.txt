include(GoogleTest)

# One test program per library, so each part builds and runs on its own.
function(dpslam_test_program name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main dpslam_warnings)
  target_compile_definitions(${name} PRIVATE
    DPSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DPSLAM_BINARY="$<TARGET_FILE:dpslam>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

dpslam_test_program(dpmap_tests dpmap dpmap)
dpslam_test_program(models_tests models dpslam_models)
dpslam_test_program(app_tests app dpslam_app dpslam_rbpf)
dpslam_test_program(fuzz_tests fuzz dpslam_fuzz_targets)
if(TARGET app_tests)
  add_dependencies(app_tests dpslam dpslam-rbpf)
endif()
