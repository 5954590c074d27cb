# The dependency rule of the subsystems (doc/architecture.md), checked on every build and by the
# `layout_rule` test:  cmake -DSP_ROOT=<package root> -P check_layout.cmake
#
# Each subsystem's sources (include/substation_perception/<s>/ and src/<s>/) may include the project headers of
# the subsystems listed for it and nothing else; the ROS-free ones include no ROS header and no generated
# message. A violation prints every offending line and fails.
set(SP_MAY_INCLUDE_common common)
set(SP_MAY_INCLUDE_io common io)
set(SP_MAY_INCLUDE_chain common io chain)
set(SP_MAY_INCLUDE_depth common depth)
set(SP_MAY_INCLUDE_map common io chain map)
set(SP_MAY_INCLUDE_sim common io sim)
set(SP_MAY_INCLUDE_segment common io segment)
set(SP_MAY_INCLUDE_ros common io chain map depth sim segment ros)
set(SP_ROS_FREE common io chain depth map sim segment)
# What a ROS-free file may not include: ROS itself, its message packages, and this package's generated messages.
set(SP_ROS_HEADER_REGEX
    "#[ \t]*include[ \t]*[<\"](ros|nodelet|nodelet_topic_tools|pluginlib|message_filters|dynamic_reconfigure|tf2|tf2_ros|tf2_eigen|[a-z_]+_msgs|[a-z_]+_srvs|cv_bridge|image_transport|pcl_ros|pcl_conversions)/|#[ \t]*include[ \t]*[<\"]substation_perception/[A-Z]")

if(NOT SP_ROOT)
  message(FATAL_ERROR "check_layout.cmake: pass -DSP_ROOT=<package root>")
endif()
set(violations "")
set(subsystems common io chain depth map sim segment ros)
foreach(s ${subsystems})
  file(GLOB_RECURSE files ${SP_ROOT}/include/substation_perception/${s}/*.h ${SP_ROOT}/src/${s}/*.h
       ${SP_ROOT}/src/${s}/*.cpp)
  foreach(f ${files})
    file(STRINGS ${f} lines REGEX "#[ \t]*include")
    file(RELATIVE_PATH rel ${SP_ROOT} ${f})
    foreach(line ${lines})
      if(line MATCHES "#[ \t]*include[ \t]*[<\"]substation_perception/([a-z_]+)/")
        set(target ${CMAKE_MATCH_1})
        list(FIND SP_MAY_INCLUDE_${s} ${target} allowed)
        if(allowed EQUAL -1)
          string(APPEND violations "  ${rel}: ${s}/ may not include ${target}/: ${line}\n")
        endif()
      endif()
      list(FIND SP_ROS_FREE ${s} ros_free)
      if(NOT ros_free EQUAL -1 AND line MATCHES "${SP_ROS_HEADER_REGEX}")
        string(APPEND violations "  ${rel}: ${s}/ is ROS-free: ${line}\n")
      endif()
    endforeach()
  endforeach()
endforeach()
# Every header and source of the library code lives in a subsystem folder.
file(GLOB stray ${SP_ROOT}/include/substation_perception/*.h ${SP_ROOT}/src/*.cpp ${SP_ROOT}/src/*.h)
foreach(f ${stray})
  file(RELATIVE_PATH rel ${SP_ROOT} ${f})
  string(APPEND violations "  ${rel}: outside every subsystem folder\n")
endforeach()
if(violations)
  message(FATAL_ERROR "The dependency rule of doc/architecture.md is broken:\n${violations}")
endif()
