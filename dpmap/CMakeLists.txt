# The DP-Mapping core: ancestry tree, observation map, particle filter. No file I/O.
add_library(dpmap
  AncestryTree.cpp
  PoseOrder.cpp
  Resampling.cpp
  ThreadPool.cpp
)
target_include_directories(dpmap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dpmap PUBLIC Threads::Threads PRIVATE dpslam_warnings)
