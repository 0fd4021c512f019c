# Robot, motion and sensor models, error models, navigation functions, simulator.
file(GLOB DPSLAM_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dpslam_models ${DPSLAM_MODELS_SOURCES})
target_include_directories(dpslam_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dpslam_models
  PUBLIC dpmap Eigen3::Eigen mrpt::poses mrpt::obs mrpt::maps
  PRIVATE dpslam_warnings)
