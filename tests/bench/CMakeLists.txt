add_executable(dpmap_bench dpmap_bench.cpp)
target_link_libraries(dpmap_bench PRIVATE dpmap benchmark::benchmark dpslam_warnings)
