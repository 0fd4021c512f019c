# The dpslam command line: config files, readers, writers, comparison, batch runs, reports.
file(GLOB DPSLAM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM DPSLAM_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
find_package(ZLIB REQUIRED)  # FileUtil reads gzip inputs strictly (truncation/corruption errors)
add_library(dpslam_app ${DPSLAM_APP_SOURCES})
target_include_directories(dpslam_app PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(dpslam_app
  PUBLIC dpslam_models mrpt::obs mrpt::maps mrpt::slam mrpt::config mrpt::io
         ${OpenCV_LIBS} ${OCTOMAP_LIBRARIES}
  PRIVATE dpslam_warnings ZLIB::ZLIB)
target_compile_definitions(dpslam_app PUBLIC DPSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(dpslam main.cpp)
target_link_libraries(dpslam PRIVATE dpslam_app dpslam_warnings)
