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
  cv_bridge
  diagnostic_msgs
  dynamic_reconfigure
  geometry_msgs
  image_transport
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
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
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
# Each .cfg is named after the class it generates (gen.generate(..., "<Name>Reconfigure")): dynamic_reconfigure
# declares <file name>Config.h as the output, and a name that differs makes every build regenerate the headers
# and recompile every nodelet.
generate_dynamic_reconfigure_options(
  cfg/AxisSearchReconfigure.cfg
  cfg/BoxDepthReconfigure.cfg
  cfg/CuboidPoseReconfigure.cfg
  cfg/MaskCropReconfigure.cfg
  cfg/PlaneSegmentationReconfigure.cfg
)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_common ${PROJECT_NAME}_io ${PROJECT_NAME}_chain ${PROJECT_NAME}_depth ${PROJECT_NAME}_map
    ${PROJECT_NAME}_sim ${PROJECT_NAME}_segment ${PROJECT_NAME}_ros ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS
    cv_bridge
    diagnostic_msgs
    dynamic_reconfigure
    geometry_msgs
    image_transport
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

# ---------------------------------------------------------------- the ROS-free core, one library per subsystem
# Each links only the subsystems the dependency rule lets it use (doc/architecture.md); --no-undefined makes a call
# into any other one a link error, and cmake/check_layout.cmake fails the build on a forbidden #include.
add_custom_target(${PROJECT_NAME}_layout_check
  COMMAND ${CMAKE_COMMAND} -DSP_ROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layout.cmake
  COMMENT "Checking the subsystems' dependency rule")

# sp_library(<subsystem> [USES <subsystems>...] [LIBS <libraries>...] [PCL] [OCTOMAP]): a macro, not a function,
# so that catkin_lint sees the targets it defines.
macro(sp_library subsystem)
  cmake_parse_arguments(SP_LIB "PCL;OCTOMAP" "" "USES;LIBS" ${ARGN})
  file(GLOB_RECURSE SP_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${subsystem}/*.cpp)
  add_library(${PROJECT_NAME}_${subsystem} ${SP_LIB_SOURCES})
  target_compile_options(${PROJECT_NAME}_${subsystem} PRIVATE ${SP_WARNINGS})
  set_property(TARGET ${PROJECT_NAME}_${subsystem} APPEND_STRING PROPERTY LINK_FLAGS " -Wl,--no-undefined")
  foreach(SP_LIB_USED ${SP_LIB_USES})
    target_link_libraries(${PROJECT_NAME}_${subsystem} ${PROJECT_NAME}_${SP_LIB_USED})
  endforeach()
  target_link_libraries(${PROJECT_NAME}_${subsystem} ${SP_LIB_LIBS})
  if(SP_LIB_PCL)  # PCL only where a source includes it: its headers cost far more to compile than the rest
    target_include_directories(${PROJECT_NAME}_${subsystem} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_compile_definitions(${PROJECT_NAME}_${subsystem} PRIVATE ${PCL_DEFINITIONS})
  endif()
  if(SP_LIB_OCTOMAP)
    target_include_directories(${PROJECT_NAME}_${subsystem} SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  endif()
  add_dependencies(${PROJECT_NAME}_${subsystem} ${PROJECT_NAME}_layout_check)
endmacro()

sp_library(common)
sp_library(io USES common LIBS ${OpenCV_LIBS} ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES} yaml-cpp PCL)
sp_library(chain USES common io LIBS ${OpenCV_LIBS})
sp_library(depth USES common)
sp_library(map USES common io chain LIBS ${OCTOMAP_LIBRARIES} yaml-cpp OCTOMAP)
sp_library(sim USES common io LIBS ${OpenCV_LIBS} yaml-cpp)
sp_library(segment USES common io LIBS ${OpenCV_LIBS} yaml-cpp)
set(SP_CORE_LIBRARIES ${PROJECT_NAME}_common ${PROJECT_NAME}_io ${PROJECT_NAME}_chain ${PROJECT_NAME}_depth
  ${PROJECT_NAME}_map ${PROJECT_NAME}_sim ${PROJECT_NAME}_segment)

# ---------------------------------------------------------------- ROS glue shared by the nodelets, and the nodelets
file(GLOB_RECURSE SP_ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
add_library(${PROJECT_NAME}_ros ${SP_ROS_SOURCES})
target_compile_options(${PROJECT_NAME}_ros PRIVATE ${SP_WARNINGS})
target_link_libraries(${PROJECT_NAME}_ros ${SP_CORE_LIBRARIES} ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg
  ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_layout_check)

file(GLOB SP_NODELET_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nodelets/*.cpp)
add_library(${PROJECT_NAME}_nodelets ${SP_NODELET_SOURCES})
target_compile_options(${PROJECT_NAME}_nodelets PRIVATE ${SP_WARNINGS})
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_ros ${SP_CORE_LIBRARIES} ${catkin_LIBRARIES})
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
  target_link_libraries(${tool} ${SP_CORE_LIBRARIES})
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
# export_dataset finds config/scenes/<name>.yaml in the package.
target_compile_definitions(export_dataset PRIVATE SP_SHARE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB SP_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
foreach(bench_src ${SP_BENCH_SOURCES})
  get_filename_component(bench ${bench_src} NAME_WE)
  add_executable(${bench} ${bench_src})
  target_compile_options(${bench} PRIVATE ${SP_WARNINGS})
  target_compile_definitions(${bench} PRIVATE SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR}/test/support)
  target_link_libraries(${bench} ${SP_CORE_LIBRARIES})
endforeach()
# bench_chain measures PCL's SACSegmentation next to our RANSAC.
target_include_directories(bench_chain SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_chain PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(bench_chain ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES})
target_include_directories(bench_enclosure_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(bench_enclosure_map ${OCTOMAP_LIBRARIES})

# ---------------------------------------------------------------- ROS nodes
add_executable(demo_monitor src/nodes/demo_monitor.cpp)
target_compile_options(demo_monitor PRIVATE ${SP_WARNINGS})
target_link_libraries(demo_monitor ${PROJECT_NAME}_ros ${catkin_LIBRARIES})
add_dependencies(demo_monitor ${PROJECT_NAME}_generate_messages_cpp)

# screenshot_colours: counts the map's and the enclosures' colours in an rviz screenshot (the rviz check of
# test/rviz; users can run it on their own screenshots too).
add_executable(screenshot_colours test/rviz/screenshot_colours.cpp)
target_compile_options(screenshot_colours PRIVATE ${SP_WARNINGS})
target_link_libraries(screenshot_colours ${PROJECT_NAME}_ros ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(screenshot_colours ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------- install
install(TARGETS ${SP_CORE_LIBRARIES} ${PROJECT_NAME}_ros ${PROJECT_NAME}_nodelets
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
  function(sp_test_target target)
    target_compile_options(${target} PRIVATE ${SP_WARNINGS})
    target_compile_definitions(${target} PRIVATE SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      SP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/test/support)
    target_link_libraries(${target} gtest_main)
  endfunction()
  find_package(rostest REQUIRED)
  find_package(roslaunch REQUIRED)
  find_package(rosbag REQUIRED)

  # test/unit/<subsystem>/test_*.cpp: gtests without a master; those under ros/ test the ROS glue.
  file(GLOB SP_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/*/test_*.cpp)
  foreach(test_src ${SP_UNIT_TESTS})
    get_filename_component(test_name ${test_src} NAME_WE)
    get_filename_component(test_dir ${test_src} DIRECTORY)
    get_filename_component(subsystem ${test_dir} NAME)
    catkin_add_gtest(${test_name} ${test_src} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    sp_test_target(${test_name})
    target_link_libraries(${test_name} ${SP_CORE_LIBRARIES})
    if(subsystem STREQUAL "ros")
      target_link_libraries(${test_name} ${PROJECT_NAME}_ros ${catkin_LIBRARIES})
      add_dependencies(${test_name} ${PROJECT_NAME}_generate_messages_cpp)
    endif()
  endforeach()

  # BoxDepth's other instruction paths, which this machine's CPU would not take: SSE2 only (CPUs without AVX2)
  # and scalar (other architectures). The same tests against the same reference, with box_depth*.cpp compiled
  # in (the executable's copies take the place of the library's).
  foreach(variant sse2 scalar)
    set(test_name test_box_depth_${variant})
    catkin_add_gtest(${test_name} test/unit/depth/test_box_depth.cpp src/depth/box_depth.cpp
      src/depth/box_depth_avx2.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    sp_test_target(${test_name})
    if(variant STREQUAL "sse2")
      target_compile_definitions(${test_name} PRIVATE SP_BOX_DEPTH_NO_AVX2)
    else()
      target_compile_definitions(${test_name} PRIVATE SP_BOX_DEPTH_NO_SIMD)
    endif()
  endforeach()

  # test/fuzz: libFuzzer targets for what reads outside data. scripts/fuzz builds them with clang and
  # -D${PROJECT_NAME}_FUZZ=ON; in every other build each replays its corpus (seeds and the regression inputs of
  # crashes found) as a test, in seconds.
  option(${PROJECT_NAME}_FUZZ "Build test/fuzz as libFuzzer targets (clang)" OFF)
  # A developer's check: PCL's PCD reader compiled from a PCL source tree of the installed version into
  # fuzz_scene_folder, so that ASan sees its writes (the installed library is not instrumented: the PCL 1.13 overrun
  # of regression-pcd-header-after-data showed only as damaged heap metadata). scripts/fuzz: SP_FUZZ_PCL_SOURCE.
  set(${PROJECT_NAME}_FUZZ_PCL_SOURCE "" CACHE PATH "PCL source tree (of PCL ${PCL_VERSION}) for fuzz_scene_folder")
  if(${PROJECT_NAME}_FUZZ AND ${PROJECT_NAME}_FUZZ_PCL_SOURCE)
    set(pcl_src ${${PROJECT_NAME}_FUZZ_PCL_SOURCE})
    file(STRINGS ${pcl_src}/CMakeLists.txt pcl_project REGEX "^project\\(PCL VERSION")
    string(REGEX REPLACE ".*VERSION ([0-9.]+).*" "\\1" pcl_src_version "${pcl_project}")
    if(NOT pcl_src_version VERSION_EQUAL PCL_VERSION)
      message(FATAL_ERROR "${pcl_src} is PCL '${pcl_src_version}', the installed PCL is ${PCL_VERSION}: check out "
                          "pcl-${PCL_VERSION}")
    endif()
    message(STATUS "fuzz_scene_folder: PCL's PCD reader from ${pcl_src} (${pcl_src_version}), instrumented")
  endif()
  file(GLOB SP_FUZZ_TARGETS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/fuzz/fuzz_*.cpp)
  foreach(fuzz_src ${SP_FUZZ_TARGETS})
    get_filename_component(fuzz_name ${fuzz_src} NAME_WE)
    if(${PROJECT_NAME}_FUZZ)
      add_executable(${fuzz_name} ${fuzz_src})
      target_compile_options(${fuzz_name} PRIVATE -fsanitize=fuzzer)
      target_link_libraries(${fuzz_name} -fsanitize=fuzzer)
      if(fuzz_name STREQUAL "fuzz_scene_folder" AND ${PROJECT_NAME}_FUZZ_PCL_SOURCE)
        # The executable's definitions take the place of libpcl_io's (the static io library calls them).
        target_sources(${fuzz_name} PRIVATE ${pcl_src}/io/src/pcd_io.cpp)
        # Not our code: no warnings; and PCL's cast of an out-of-range number into an integer field (UB that x86
        # turns into a wrong value, not a crash) is PCL's, not looked for: its memory errors are.
        set_source_files_properties(${pcl_src}/io/src/pcd_io.cpp PROPERTIES
          COMPILE_OPTIONS "-w;-fno-sanitize=float-cast-overflow")
        target_include_directories(${fuzz_name} SYSTEM BEFORE PRIVATE ${pcl_src}/io/include)
        target_include_directories(${fuzz_name} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
      endif()
    else()
      add_executable(${fuzz_name} ${fuzz_src} ${PROJECT_SOURCE_DIR}/test/fuzz/replay_main.cpp)
      add_test(NAME ${fuzz_name}_corpus COMMAND ${fuzz_name} --expect ${PROJECT_SOURCE_DIR}/test/fuzz/regressions.tsv
               ${PROJECT_SOURCE_DIR}/test/fuzz/corpus/${fuzz_name})
    endif()
    target_compile_options(${fuzz_name} PRIVATE ${SP_WARNINGS})
    target_compile_definitions(${fuzz_name} PRIVATE SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_libraries(${fuzz_name} ${PROJECT_NAME}_ros ${SP_CORE_LIBRARIES} ${catkin_LIBRARIES})
    add_dependencies(${fuzz_name} ${PROJECT_NAME}_generate_messages_cpp)
  endforeach()

  # fit_scene's front ends on a real scene (skipped, code 77, where ../shared is absent).
  add_test(NAME fit_scene_segmenters COMMAND ${PROJECT_SOURCE_DIR}/test/tools/fit_scene_segmenters.sh
           $<TARGET_FILE:fit_scene> ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/../shared)
  set_tests_properties(fit_scene_segmenters PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME export_dataset COMMAND ${PROJECT_SOURCE_DIR}/test/tools/export_dataset.sh $<TARGET_FILE:export_dataset>)

  # kill -9 of the demo's manager while it maps (scripts/kill_test; 50 kills by hand, 3 here).
  add_test(NAME kill_test_short COMMAND ${CMAKE_COMMAND} -E env SP_KILL_NO_BUILD=1 SP_KILL_PORT=11517
           SP_WORKSPACE=${CMAKE_BINARY_DIR}/..
           ${PROJECT_SOURCE_DIR}/scripts/kill_test 3 2)

  # The dependency rule: the check passes on this tree and fails on a tree that breaks it.
  add_test(NAME layout_rule
    COMMAND ${CMAKE_COMMAND} -DSP_ROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layout.cmake)
  add_test(NAME layout_rule_catches_violation
    COMMAND ${CMAKE_COMMAND} -DSP_ROOT=${PROJECT_SOURCE_DIR}/test/layout/broken -P
            ${PROJECT_SOURCE_DIR}/cmake/check_layout.cmake)
  set_tests_properties(layout_rule_catches_violation PROPERTIES
    PASS_REGULAR_EXPRESSION "chain/ may not include sim/.*depth/ is ROS-free.*outside every subsystem folder")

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
      target_compile_definitions(rostest_${test_name} PRIVATE SP_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
        SP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    else()
      add_rostest(test/rostest/${test_name}.test)
    endif()
  endforeach()

  # bag_replay writes its bag with the rosbag C++ API.
  target_include_directories(rostest_bag_replay SYSTEM PRIVATE ${rosbag_INCLUDE_DIRS})
  target_link_libraries(rostest_bag_replay ${rosbag_LIBRARIES})

  roslaunch_add_file_check(launch USE_TEST_DEPENDENCIES)

  # The rviz check of the map view (issue: map and enclosure markers visible in a screenshot under Xvfb).
  add_test(NAME rviz_map_screenshot
    COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh ${PROJECT_SOURCE_DIR}/test/rviz/check_map_screenshot.sh
            $<TARGET_FILE:screenshot_colours>
            ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/substation_map.png)
endif()
