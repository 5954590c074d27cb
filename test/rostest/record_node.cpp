// rostest: scripts/record on the simulated camera (realsense2_camera's topic names); `rosbag info --yaml` of the bag.
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <sstream>
#include <string>

namespace
{
std::string g_script;

std::string run(const std::string& command)
{
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
  if (!pipe) return out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe.get()) != nullptr) out += buf.data();
  return out;
}

/// topic -> messages, from `rosbag info --yaml`'s topics list.
std::map<std::string, long> topicCounts(const std::string& yaml)
{
  std::map<std::string, long> counts;
  std::istringstream in(yaml);
  std::string line, topic;
  while (std::getline(in, line))
  {
    const auto t = line.find("topic: ");
    if (t != std::string::npos) topic = line.substr(t + 7);
    const auto m = line.find("messages: ");
    if (m != std::string::npos && !topic.empty()) counts[topic] = std::atol(line.c_str() + m + 10);
  }
  return counts;
}
}  // namespace

TEST(Record, TheBagHoldsWhatReplayNeeds)
{
  ros::WallDuration(2.0).sleep();  // the camera is publishing
  char tmpl[] = "/tmp/sp_record_XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string bag = std::string(tmpl) + "/camera.bag";
  ASSERT_EQ(
      std::system(("bash " + g_script + " --duration 3 -o " + std::string(tmpl) + "/camera > /dev/null 2>&1").c_str()),
      0);
  const std::string yaml = run("rosbag info --yaml " + bag);
  const std::map<std::string, long> counts = topicCounts(yaml);
  for (const char* topic :
       {"/camera/aligned_depth_to_color/image_raw", "/camera/color/image_raw", "/camera/color/camera_info", "/tf"})
  {
    ASSERT_EQ(counts.count(topic), 1u) << topic << " not in the bag:\n" << yaml;
    EXPECT_GE(counts.at(topic), 15) << topic;  // 3 s at 10 Hz
  }
  EXPECT_EQ(counts.count("/camera/points"), 0u) << "the clouds are not recorded";
  // Bytes a frame against the 640 x 480 x 16 bytes of a cloud.
  const long size = std::atol(run("stat -c %s " + bag).c_str());
  const double frames = static_cast<double>(counts.at("/camera/aligned_depth_to_color/image_raw"));
  const double cloud_bytes = 640.0 * 480.0 * 16.0;
  std::printf("scripts/record: %.0f frames, %.2f MB a frame against %.2f MB for the cloud: %.1fx smaller\n", frames,
              size / frames / 1e6, cloud_bytes / 1e6, cloud_bytes * frames / size);
  EXPECT_GT(cloud_bytes * frames / size, 2.5);  // raw depth + rgb8 are 5 bytes a pixel: 3.2x at most
  std::system(("rm -rf " + std::string(tmpl)).c_str());
}

TEST(Record, ABadCameraNameIsRefused)
{
  EXPECT_NE(std::system(("bash " + g_script + " --camera kinect -o /tmp/sp_never > /dev/null 2>&1").c_str()), 0);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "record_test");
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]).find("/scripts/record") != std::string::npos) g_script = argv[i];
  if (g_script.empty()) g_script = "scripts/record";
  return RUN_ALL_TESTS();
}
