# The dpslam command line: config files, readers, writers, comparison, batch runs, reports.
# MRPT's RBPF (mrpt-slam, which pulls in ~120 more shared libraries: ~30 MB resident) is only in
# the helper program dpslam-rbpf, which `dpslam rbpf` (and so `dpslam compare`) executes.
set(DPSLAM_RBPF_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/RbpfCommand.cpp
                        ${CMAKE_CURRENT_SOURCE_DIR}/RbpfMrpt.cpp)
file(GLOB DPSLAM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM DPSLAM_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/rbpf_main.cpp ${DPSLAM_RBPF_SOURCES})
find_package(ZLIB REQUIRED)  # FileUtil reads gzip inputs strictly (truncation/corruption errors)
add_library(dpslam_app ${DPSLAM_APP_SOURCES})
target_include_directories(dpslam_app PUBLIC ${PROJECT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(dpslam_app
  PUBLIC dpslam_models mrpt::obs mrpt::maps mrpt::bayes mrpt::config mrpt::io
         ${OpenCV_LIBS} ${OCTOMAP_LIBRARIES}
  PRIVATE dpslam_warnings ZLIB::ZLIB)
target_compile_definitions(dpslam_app PUBLIC DPSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_library(dpslam_rbpf ${DPSLAM_RBPF_SOURCES})
target_link_libraries(dpslam_rbpf PUBLIC dpslam_app mrpt::slam PRIVATE dpslam_warnings)

add_executable(dpslam main.cpp)
if(DPSLAM_USE_MIMALLOC)
  # First on the link line: its malloc and operator new take the place of glibc's for the
  # whole process (MRPT, OpenCV and OctoMap included).
  target_link_libraries(dpslam PRIVATE mimalloc)
  target_compile_definitions(dpslam PRIVATE DPSLAM_USE_MIMALLOC)
endif()
target_link_libraries(dpslam PRIVATE dpslam_app dpslam_warnings)
add_executable(dpslam-rbpf rbpf_main.cpp)
target_link_libraries(dpslam-rbpf PRIVATE dpslam_rbpf dpslam_warnings)
# Building dpslam builds its helper too (the README's commands build the target dpslam only
# when they name one).
add_dependencies(dpslam dpslam-rbpf)

# `cmake --install build [--prefix DIR]`: both programs into DIR/bin (dpslam finds its helper
# beside itself).
include(GNUInstallDirs)
install(TARGETS dpslam dpslam-rbpf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
