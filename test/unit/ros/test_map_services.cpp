// EnclosureMap's services without a master: save then load round trip in a temporary directory, bad names
// rejected with the reason, a failed load leaves the map unchanged, an unreadable map blocks the autosave until
// a save, clear_bbx removes voxels and enclosures, list filters tentative ones, reset, get_inspection_path; a map
// directory that turns read-only or full: the autosave says why, the map stays in memory and on disk, it saves again
// once it can.
#include "substation_perception/map/map_store.h"
#include "substation_perception/ros/map/services.h"

#include "scratch_mount.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

namespace sp = substation_perception;

namespace
{
sp::core::EnclosureObservation obs(const Eigen::Vector3d& p, double stamp)
{
  sp::core::EnclosureObservation o;
  o.class_name = "cabinet_large";
  o.dimensions = Eigen::Vector3d(0.80, 0.60, 2.00);
  o.position = p;
  for (int i = 0; i < 6; ++i) o.covariance[i * 7] = 1e-4;
  o.face = "-y";
  o.stamp = stamp;
  return o;
}

std::string tempDir()
{
  char tmpl[] = "/tmp/test_map_services_XXXXXX";
  const char* d = ::mkdtemp(tmpl);
  if (d == nullptr) throw std::runtime_error("mkdtemp failed");
  return d;
}

class MapServicesTest : public ::testing::Test
{
protected:
  MapServicesTest() : state_(sp::core::OccupancyMapConfig(), sp::core::EnclosureRegistryConfig())
  {
    ros::Time::init();  // the handlers stamp with ros::Time::now(); no master needed
    config_.directory = tempDir();
    config_.name = "bay";
    services_.reset(new sp::MapServices(&state_, config_, "test_map_services"));
  }
  ~MapServicesTest() override
  {
    if (std::system(("rm -rf '" + config_.directory + "'").c_str()) != 0)
      ADD_FAILURE() << "cannot remove the directory";
  }

  /// Two confirmed cabinets at x = 0 and x = 2 and a tentative one at x = 4; the boxes in the octree.
  void fill()
  {
    for (int i = 0; i < state_.registry.config().confirm_sightings; ++i)
    {
      state_.registry.observe(obs(Eigen::Vector3d(0, 0, 1), i));
      state_.registry.observe(obs(Eigen::Vector3d(2, 0, 1), i));
    }
    state_.registry.observe(obs(Eigen::Vector3d(4, 0, 1), 0));
    for (const auto& e : state_.registry.enclosures()) state_.map.insertBox(e.pose(), e.dimensions);
  }

  std::vector<sp::Enclosure> list(bool include_tentative = false)
  {
    sp::ListEnclosures::Request req;
    sp::ListEnclosures::Response res;
    req.include_tentative = include_tentative;
    EXPECT_TRUE(services_->onList(req, res));
    EXPECT_EQ(res.enclosures.header.frame_id, "map");
    return res.enclosures.enclosures;
  }

  sp::MapState state_;
  sp::MapServicesConfig config_;
  std::unique_ptr<sp::MapServices> services_;
};
}  // namespace

TEST_F(MapServicesTest, SaveThenLoadRoundTripsTheRegistryAndTheOctree)
{
  fill();
  const std::vector<sp::Enclosure> saved = list(true);
  ASSERT_EQ(saved.size(), 3u);
  const std::size_t leaves = state_.map.leafCount();
  ASSERT_GT(leaves, 0u);

  sp::SaveMap::Request save;
  sp::SaveMap::Response saved_res;
  ASSERT_TRUE(services_->onSave(save, saved_res));  // empty name: ~map_name
  ASSERT_TRUE(saved_res.success) << saved_res.message;
  EXPECT_EQ(saved_res.path, config_.directory + "/bay.yaml");
  EXPECT_EQ(saved_res.message.compare(0, 15, "requested save:"), 0) << saved_res.message;
  EXPECT_TRUE(sp::core::mapExists(config_.directory, "bay"));

  std_srvs::Empty::Request empty_req;
  std_srvs::Empty::Response empty_res;
  ASSERT_TRUE(services_->onReset(empty_req, empty_res));
  EXPECT_TRUE(list(true).empty());
  EXPECT_EQ(state_.map.leafCount(), 0u);

  sp::LoadMap::Request load;
  sp::LoadMap::Response loaded_res;
  ASSERT_TRUE(services_->onLoad(load, loaded_res));
  ASSERT_TRUE(loaded_res.success) << loaded_res.message;
  EXPECT_EQ(loaded_res.enclosures, 3u);
  EXPECT_NE(loaded_res.message.find("loaded 'bay'"), std::string::npos) << loaded_res.message;
  EXPECT_EQ(state_.map.leafCount(), leaves);
  const std::vector<sp::Enclosure> back = list(true);
  ASSERT_EQ(back.size(), saved.size());
  for (std::size_t i = 0; i < back.size(); ++i)
  {
    EXPECT_EQ(back[i].id, saved[i].id);
    EXPECT_EQ(back[i].times_seen, saved[i].times_seen);
    EXPECT_EQ(back[i].confirmed, saved[i].confirmed);
    EXPECT_EQ(back[i].pose.pose.position.x, saved[i].pose.pose.position.x);
  }
}

TEST_F(MapServicesTest, BadNamesAreRejectedWithTheReasonAndNothingIsWritten)
{
  fill();
  for (const std::string bad : {"../evil", "a/b", ".."})
  {
    sp::SaveMap::Request req;
    sp::SaveMap::Response res;
    req.name = bad;
    ASSERT_TRUE(services_->onSave(req, res));
    EXPECT_FALSE(res.success) << bad;
    EXPECT_EQ(res.message, sp::core::checkMapName(bad));
    EXPECT_FALSE(res.message.empty());
  }
  EXPECT_NE(::access((config_.directory + "/../evil.yaml").c_str(), F_OK), 0);

  // A map that is not there: the load fails, says so, and the current map stays.
  sp::LoadMap::Request req;
  sp::LoadMap::Response res;
  req.name = "nothing_here";
  ASSERT_TRUE(services_->onLoad(req, res));
  EXPECT_FALSE(res.success);
  EXPECT_NE(res.message.find("(current map unchanged)"), std::string::npos) << res.message;
  EXPECT_EQ(list(true).size(), 3u);
}

TEST_F(MapServicesTest, WithoutADirectoryNothingIsSaved)
{
  sp::MapServicesConfig none;
  sp::MapServices services(&state_, none, "test_map_services");
  std::string message;
  EXPECT_FALSE(services.save("map", "requested", &message));
  EXPECT_NE(message.find("nowhere to save"), std::string::npos) << message;
}

TEST_F(MapServicesTest, AnUnreadableMapBlocksTheAutosaveUntilASave)
{
  fill();
  std::string message;
  ASSERT_TRUE(services_->save("bay", "requested", &message)) << message;
  {
    std::ofstream(config_.directory + "/bay.yaml") << "not: [a map";
  }
  const std::string corrupt = config_.directory + "/bay.yaml";

  sp::MapState fresh{sp::core::OccupancyMapConfig(), sp::core::EnclosureRegistryConfig()};
  sp::MapServices services(&fresh, config_, "test_map_services");
  services.loadOnStart();
  EXPECT_TRUE(services.autosaveBlocked());
  EXPECT_TRUE(fresh.registry.enclosures().empty());
  EXPECT_NE(services.autosave().find("autosave off"), std::string::npos);  // must not overwrite the unreadable map
  std::ifstream in(corrupt);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), "not: [a map");

  sp::SaveMap::Request req;
  sp::SaveMap::Response res;
  ASSERT_TRUE(services.onSave(req, res));
  EXPECT_TRUE(res.success) << res.message;
  EXPECT_FALSE(services.autosaveBlocked());
}

namespace
{
std::vector<std::string> filesIn(const std::string& directory)
{
  std::vector<std::string> files;
  DIR* dir = ::opendir(directory.c_str());
  if (dir == nullptr) return files;
  while (const dirent* e = ::readdir(dir))
    if (e->d_name[0] != '.') files.push_back(e->d_name);
  ::closedir(dir);
  std::sort(files.begin(), files.end());
  return files;
}

/// The map on disk, read without touching the one in memory: its enclosures (-1 when it cannot be read).
long enclosuresOnDisk(const std::string& directory)
{
  sp::core::OccupancyMap map{sp::core::OccupancyMapConfig()};
  sp::core::EnclosureRegistry registry{sp::core::EnclosureRegistryConfig()};
  try
  {
    sp::core::loadMap(directory, "bay", &map, &registry);
  }
  catch (const std::exception& e)
  {
    ADD_FAILURE() << e.what();
    return -1;
  }
  return static_cast<long>(registry.enclosures().size());
}

class MapDirectoryFaults : public MapServicesTest
{
protected:
  MapDirectoryFaults() : disk_(256 * 1024)
  {
    config_.directory = disk_.path() + "/maps";
    services_.reset(new sp::MapServices(&state_, config_, "test_map_services"));
  }
  sp::test::ScratchMount disk_;
};
}  // namespace

TEST_F(MapDirectoryFaults, ReadOnlyDirectoryFailsClearlyKeepsTheMapAndSavesOnceWritable)
{
  if (!disk_.ok()) GTEST_SKIP() << "no tmpfs of the test's own: " << disk_.reason();
  fill();
  ASSERT_EQ(services_->autosave(), "");
  const std::vector<std::string> saved_files = filesIn(config_.directory);
  ASSERT_EQ(enclosuresOnDisk(config_.directory), 3);

  ASSERT_TRUE(disk_.setReadOnly(true));
  state_.registry.observe(obs(Eigen::Vector3d(6, 0, 1), 10));  // a fourth, only in memory
  for (int attempt = 0; attempt < 3; ++attempt)                // every autosave tries again, and says why it could not
  {
    const std::string problem = services_->autosave();
    EXPECT_NE(problem.find("autosave save of 'bay' failed"), std::string::npos) << problem;
    EXPECT_NE(problem.find("Read-only file system"), std::string::npos) << problem;
    EXPECT_NE(problem.find(config_.directory), std::string::npos) << problem;  // which file
  }
  EXPECT_EQ(state_.registry.enclosures().size(), 4u);  // the map stays in memory
  EXPECT_EQ(filesIn(config_.directory), saved_files);
  EXPECT_EQ(enclosuresOnDisk(config_.directory), 3);  // and the last save on disk, readable

  ASSERT_TRUE(disk_.setReadOnly(false));
  EXPECT_EQ(services_->autosave(), "");
  EXPECT_EQ(enclosuresOnDisk(config_.directory), 4);
}

TEST_F(MapDirectoryFaults, FullDiskFailsClearlyLeavesNoPartialFilesAndSavesOnceThereIsRoom)
{
  if (!disk_.ok()) GTEST_SKIP() << "no tmpfs of the test's own: " << disk_.reason();
  fill();
  ASSERT_EQ(services_->autosave(), "");
  const std::vector<std::string> saved_files = filesIn(config_.directory);

  state_.registry.observe(obs(Eigen::Vector3d(6, 0, 1), 10));
  ASSERT_GT(disk_.fill(), 0u);
  for (int attempt = 0; attempt < 3; ++attempt)
  {
    const std::string problem = services_->autosave();
    EXPECT_NE(problem.find("No space left on device"), std::string::npos) << problem;
  }
  EXPECT_EQ(state_.registry.enclosures().size(), 4u);
  EXPECT_EQ(filesIn(config_.directory), saved_files);  // no .tmp and no uncommitted octree left taking room
  EXPECT_EQ(enclosuresOnDisk(config_.directory), 3);

  // Room for the octree but not for the YAML after it: the new octree is removed again.
  disk_.unfill();
  const std::string tree = state_.map.toBinary();
  {
    std::ofstream(disk_.path() + "/probe") << tree;  // how much the octree takes
  }
  ::unlink((disk_.path() + "/probe").c_str());
  disk_.fill();
  // Free just the octree's pages: truncate the filler by the tree's size rounded up to pages, minus one page for the
  // YAML (which needs its own).
  const std::size_t page = 4096, tree_pages = (tree.size() + page - 1) / page;
  struct stat st;
  ASSERT_EQ(::stat(disk_.filler().c_str(), &st), 0);
  ASSERT_EQ(::truncate(disk_.filler().c_str(), st.st_size - static_cast<off_t>(tree_pages * page)), 0);
  const std::string problem = services_->autosave();
  EXPECT_NE(problem.find("No space left on device"), std::string::npos) << problem;
  EXPECT_NE(problem.find("bay.yaml.tmp"), std::string::npos) << problem;  // it failed at the YAML
  EXPECT_EQ(filesIn(config_.directory), saved_files);

  disk_.unfill();
  EXPECT_EQ(services_->autosave(), "");
  EXPECT_EQ(enclosuresOnDisk(config_.directory), 4);
}

TEST_F(MapServicesTest, ClearBoxRemovesVoxelsAndEnclosuresInside)
{
  fill();
  sp::ClearBox::Request req;
  sp::ClearBox::Response res;
  req.min.x = 1.5;
  req.min.y = -1;
  req.min.z = -1;
  req.max.x = 2.5;
  req.max.y = 1;
  req.max.z = 3;
  const std::size_t before = state_.map.occupiedVoxels().size();
  ASSERT_TRUE(services_->onClearBox(req, res));
  EXPECT_TRUE(res.success);
  EXPECT_EQ(res.removed_enclosures, 1u);
  EXPECT_GT(res.cleared_voxels, 0u);
  EXPECT_LT(state_.map.occupiedVoxels().size(), before);
  EXPECT_GT(state_.map.occupancy(Eigen::Vector3d(0, 0, 1)), 0.5);  // the other cabinet stays
  EXPECT_LT(state_.map.occupancy(Eigen::Vector3d(2, 0, 1)), 0.5);
  ASSERT_EQ(list().size(), 1u);

  req.max.x = 1.0;  // min > max
  ASSERT_TRUE(services_->onClearBox(req, res));
  EXPECT_FALSE(res.success);
  EXPECT_EQ(res.message, "min must be finite and <= max on every axis");
}

TEST_F(MapServicesTest, ListLeavesOutTentativeEnclosuresUnlessAsked)
{
  fill();
  const std::vector<sp::Enclosure> confirmed = list();
  ASSERT_EQ(confirmed.size(), 2u);
  for (const auto& e : confirmed)
  {
    EXPECT_TRUE(e.confirmed);
    EXPECT_EQ(e.times_seen, 5u);
    EXPECT_EQ(e.most_seen_face, "-y");
  }
  const std::vector<sp::Enclosure> all = list(true);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_FALSE(all[2].confirmed);
  EXPECT_NEAR(all[2].pose.pose.position.x, 4.0, 1e-9);
}

TEST_F(MapServicesTest, InspectionPathAroundAnEnclosureFace)
{
  fill();
  sp::GetInspectionPath::Request req;
  sp::GetInspectionPath::Response res;
  req.id = list().front().id;
  ASSERT_TRUE(services_->onGetPath(req, res));
  ASSERT_TRUE(res.success) << res.message;
  EXPECT_EQ(res.face, "-y");
  EXPECT_EQ(res.path.header.frame_id, "map");
  ASSERT_EQ(res.path.poses.size(), 57u);
  for (const auto& p : res.path.poses) EXPECT_NEAR(p.pose.position.y, -0.4, 1e-6);
  req.standoff = 0.2;
  ASSERT_TRUE(services_->onGetPath(req, res));
  for (const auto& p : res.path.poses) EXPECT_NEAR(p.pose.position.y, -0.5, 1e-6);
  req.face = "+q";
  ASSERT_TRUE(services_->onGetPath(req, res));
  EXPECT_FALSE(res.success);
  EXPECT_NE(res.message.find("face '+q' is not one of +x -x +y -y +z -z"), std::string::npos) << res.message;
  req.id = 999;
  req.face = "";
  ASSERT_TRUE(services_->onGetPath(req, res));
  EXPECT_EQ(res.message, "no enclosure 999");
}
