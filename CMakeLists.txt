cmake_minimum_required(VERSION 3.10)
project(substation_perception)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# C++14 for the project's code, so it builds on older ROS 1 distributions too.
set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(SP_WARNINGS -Wall -Wextra)
option(${PROJECT_NAME}_WERROR "Treat warnings in the project's own code as errors" OFF)
if(${PROJECT_NAME}_WERROR)
  list(APPEND SP_WARNINGS -Werror)
endif()

find_package(catkin REQUIRED COMPONENTS
  dynamic_reconfigure
  geometry_msgs
  message_filters
  message_generation
  nav_msgs
  nodelet
  nodelet_topic_tools
  pluginlib
  roscpp
  sensor_msgs
  std_msgs
  std_srvs
  tf2
  tf2_eigen
  tf2_ros
  visualization_msgs
)
# scripts/demo and scripts/test are developer entry points run from the source tree, not installed.
#catkin_lint: ignore uninstalled_script
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PCL REQUIRED COMPONENTS common io sample_consensus segmentation)
find_package(octomap REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(octomap_msgs QUIET)  # not in Debian: EnclosureMap publishes octomap_msgs/Octomap only where it is found

add_message_files(
  FILES
  Cuboid.msg
  CuboidArray.msg
  Detection.msg
  Enclosure.msg
  EnclosureArray.msg
  FaceArray.msg
  FacePlane.msg
  FaceRectangle.msg
  InstanceSegmentation.msg
  ObjectDistance.msg
  ObjectDistanceArray.msg
  ObjectRectangles.msg
  ProximityAlert.msg
  RectangleArray.msg
  Segment.msg
  SegmentArray.msg
  SegmentFaces.msg
)
add_service_files(
  FILES
  ClearBox.srv
  FitCuboids.srv
  GetInspectionPath.srv
  ListEnclosures.srv
  LoadMap.srv
  SaveMap.srv
)
generate_messages(DEPENDENCIES geometry_msgs nav_msgs sensor_msgs std_msgs)
generate_dynamic_reconfigure_options(
  cfg/AxisSearch.cfg
  cfg/BoxDepth.cfg
  cfg/CuboidPose.cfg
  cfg/MaskCrop.cfg
  cfg/PlaneSegmentation.cfg
)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS
    dynamic_reconfigure
    geometry_msgs
    message_filters
    message_runtime
    nav_msgs
    nodelet
    nodelet_topic_tools
    pluginlib
    roscpp
    sensor_msgs
    std_msgs
    std_srvs
    tf2
    tf2_eigen
    tf2_ros
    visualization_msgs
  DEPENDS EIGEN3 OCTOMAP OpenCV PCL
)

include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ---------------------------------------------------------------- core (ROS-free)
file(GLOB SP_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(${PROJECT_NAME}_core ${SP_CORE_SOURCES})
target_include_directories(${PROJECT_NAME}_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
target_compile_options(${PROJECT_NAME}_core PRIVATE ${SP_WARNINGS})
target_compile_definitions(${PROJECT_NAME}_core PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(${PROJECT_NAME}_core ${OpenCV_LIBS} ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES}
  ${OCTOMAP_LIBRARIES} yaml-cpp)

# ---------------------------------------------------------------- nodelets (thin ROS glue)
file(GLOB SP_NODELET_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp ${PROJECT_SOURCE_DIR}/src/nodelets/*.cpp)
add_library(${PROJECT_NAME}_nodelets ${SP_NODELET_SOURCES})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE ${SP_WARNINGS})
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg
  ${catkin_EXPORTED_TARGETS})
if(octomap_msgs_FOUND)
  target_compile_definitions(${PROJECT_NAME}_nodelets PRIVATE SP_HAVE_OCTOMAP_MSGS)
  target_include_directories(${PROJECT_NAME}_nodelets SYSTEM PRIVATE ${octomap_msgs_INCLUDE_DIRS})
endif()

# ---------------------------------------------------------------- tools and benchmarks
file(GLOB SP_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
foreach(tool_src ${SP_TOOL_SOURCES})
  get_filename_component(tool ${tool_src} NAME_WE)
  add_executable(${tool} ${tool_src})
  target_compile_options(${tool} PRIVATE ${SP_WARNINGS})
  target_link_libraries(${tool} ${PROJECT_NAME}_core)
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

file(GLOB SP_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
foreach(bench_src ${SP_BENCH_SOURCES})
  get_filename_component(bench ${bench_src} NAME_WE)
  add_executable(${bench} ${bench_src})
  target_compile_options(${bench} PRIVATE ${SP_WARNINGS})
  target_compile_definitions(${bench} PRIVATE SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared" ${PCL_DEFINITIONS})
  target_include_directories(${bench} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  # bench_chain measures PCL's SACSegmentation next to our RANSAC.
  target_link_libraries(${bench} ${PROJECT_NAME}_core ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES})
endforeach()
target_include_directories(bench_enclosure_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(bench_enclosure_map ${OCTOMAP_LIBRARIES})

# ---------------------------------------------------------------- ROS nodes
add_executable(demo_monitor src/nodes/demo_monitor.cpp)
target_compile_options(demo_monitor PRIVATE ${SP_WARNINGS})
target_link_libraries(demo_monitor ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES})
add_dependencies(demo_monitor ${PROJECT_NAME}_generate_messages_cpp)

# screenshot_colours: counts the map's and the enclosures' colours in an rviz screenshot (the rviz check of
# test/rviz; users can run it on their own screenshots too).
add_executable(screenshot_colours test/rviz/screenshot_colours.cpp)
target_compile_options(screenshot_colours PRIVATE ${SP_WARNINGS})
target_link_libraries(screenshot_colours ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(screenshot_colours ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------- install
install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(TARGETS demo_monitor screenshot_colours RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(PROGRAMS scripts/rviz_screenshot DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---------------------------------------------------------------- tests
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)

  file(GLOB SP_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/test_*.cpp)
  foreach(test_src ${SP_UNIT_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    catkin_add_gtest(${test_name} ${test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_compile_options(${test_name} PRIVATE ${SP_WARNINGS})
    target_compile_definitions(${test_name} PRIVATE SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      SP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
    target_link_libraries(${test_name} gtest_main)
    if(test_name MATCHES "^test_ros_")  # tests of the ROS glue, still without a master
      target_link_libraries(${test_name} ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES})
      add_dependencies(${test_name} ${PROJECT_NAME}_generate_messages_cpp)
    else()
      target_link_libraries(${test_name} ${PROJECT_NAME}_core)
    endif()
  endforeach()

  # BoxDepth's other instruction paths, which this machine's CPU would not take: SSE2 only (CPUs without AVX2)
  # and scalar (other architectures). The same tests against the same reference, with box_depth*.cpp compiled
  # in (the executable's copies take the place of the library's).
  foreach(variant sse2 scalar)
    set(test_name test_box_depth_${variant})
    catkin_add_gtest(${test_name} test/unit/test_box_depth.cpp src/core/box_depth.cpp src/core/box_depth_avx2.cpp
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_compile_options(${test_name} PRIVATE ${SP_WARNINGS})
    if(variant STREQUAL "sse2")
      target_compile_definitions(${test_name} PRIVATE SP_BOX_DEPTH_NO_AVX2)
    else()
      target_compile_definitions(${test_name} PRIVATE SP_BOX_DEPTH_NO_SIMD)
    endif()
    target_link_libraries(${test_name} gtest_main)
  endforeach()

  # rostest nodes: test/rostest/<name>_node.cpp is the gtest node of test/rostest/<name>.test
  file(GLOB SP_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(rostest_file ${SP_ROSTESTS})
    get_filename_component(test_name ${rostest_file} NAME_WE)
    set(node_src ${PROJECT_SOURCE_DIR}/test/rostest/${test_name}_node.cpp)
    if(EXISTS ${node_src})
      add_rostest_gtest(rostest_${test_name} test/rostest/${test_name}.test ${node_src})
      target_compile_options(rostest_${test_name} PRIVATE ${SP_WARNINGS})
      target_link_libraries(rostest_${test_name} ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES} ${GTEST_LIBRARIES})
      add_dependencies(rostest_${test_name} ${PROJECT_NAME}_generate_messages_cpp)
    else()
      add_rostest(test/rostest/${test_name}.test)
    endif()
  endforeach()

  roslaunch_add_file_check(launch USE_TEST_DEPENDENCIES)

  # The rviz check of the map view (issue: map and enclosure markers visible in a screenshot under Xvfb).
  add_test(NAME rviz_map_screenshot
    COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh ${PROJECT_SOURCE_DIR}/test/rviz/check_map_screenshot.sh
            $<TARGET_FILE:screenshot_colours>
            ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/substation_map.png)
endif()
