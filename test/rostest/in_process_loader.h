// The rostests' in-process nodelet manager, with demo.launch's 4 worker threads instead of nodelet's one a core
// (Loader(false)): nodelet hands a callback to an idle worker, else to the one with the fewest waiting, so with two
// threads a stage's sub-millisecond frame could wait behind the camera's render (50 ms and more under the sanitizers)
// and be superseded by the next: a counted drop these tests do not expect.
#pragma once

#include <nodelet/loader.h>
#include <ros/node_handle.h>

#include <memory>
#include <string>

/// A nodelet::Loader whose ROS API (load_nodelet, ...) is under ~<name>: loaders alive at once need distinct names.
inline std::unique_ptr<nodelet::Loader> makeLoader(const std::string& name = "loader", int worker_threads = 4)
{
  ros::NodeHandle nh("~" + name);
  nh.setParam("num_worker_threads", worker_threads);  // read by Loader(const NodeHandle&) only
  return std::unique_ptr<nodelet::Loader>(new nodelet::Loader(nh));
}
