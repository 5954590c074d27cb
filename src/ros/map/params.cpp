#include "substation_perception/ros/map/params.h"

#include "substation_perception/common/config_error.h"
#include "substation_perception/map/map_store.h"

namespace substation_perception
{
EnclosureMapParams readEnclosureMapParams(const ros::NodeHandle& pnh)
{
  EnclosureMapParams p;
  core::OccupancyMapConfig& mc = p.map;
  core::EnclosureRegistryConfig& rc = p.registry;
  MapServicesConfig& sc = p.services;
  pnh.param<std::string>("map_frame", sc.map_frame, "map");
  pnh.param("resolution", mc.resolution, mc.resolution);
  pnh.param("sensor_model/max_range", mc.max_range, mc.max_range);
  pnh.param("sensor_model/hit", mc.hit, mc.hit);
  pnh.param("sensor_model/miss", mc.miss, mc.miss);
  pnh.param("sensor_model/min", mc.min, mc.min);
  pnh.param("sensor_model/max", mc.max, mc.max);
  pnh.param("cloud_decimation", mc.cloud_decimation, mc.cloud_decimation);
  pnh.param("edge_jump_rel", mc.edge_jump_rel, mc.edge_jump_rel);
  pnh.param("confirm_sightings", rc.confirm_sightings, rc.confirm_sightings);
  pnh.param("tentative_timeout", rc.tentative_timeout_s, rc.tentative_timeout_s);
  pnh.param("association/max_centre_distance_rel", rc.max_centre_distance_rel, rc.max_centre_distance_rel);
  pnh.param("association/min_iou", rc.min_iou, rc.min_iou);
  pnh.param("association/max_rotation_deg", rc.max_rotation_deg, rc.max_rotation_deg);
  pnh.param("association/replace_evidence_ratio", rc.replace_evidence_ratio, rc.replace_evidence_ratio);
  pnh.param("insert_cloud", p.insert_cloud, true);
  pnh.param("depth_input", p.depth_input, false);
  pnh.param("cloud_insert_period", p.cloud_insert_period, 0.5);
  pnh.param("use_partial", p.use_partial, false);
  pnh.param("insert_enclosures", p.insert_enclosures, true);
  pnh.param<std::string>("map_directory", sc.directory, "");
  pnh.param<std::string>("map_name", sc.name, "map");
  pnh.param("load_on_start", p.load_on_start, true);
  pnh.param("autosave_period", p.autosave_period, 30.0);
  pnh.param("autosave_on_shutdown", p.autosave_on_shutdown, true);
  pnh.param("publish_period", p.publish_period, 1.0);
  pnh.param("hide_enclosure_voxels", p.hide_enclosure_voxels, true);
  pnh.param("publish_tf", p.publish_tf, true);
  pnh.param<std::string>("tf_prefix", p.tf_prefix, "enclosure_");
  pnh.param("queue_size", p.queue_size, 10);
  pnh.param("inspection_id", p.inspection_id, 0);
  pnh.param<std::string>("inspection/face", sc.inspection.face, "");
  pnh.param("inspection/standoff", sc.inspection.standoff, 0.10);
  pnh.param("inspection/step", sc.inspection.step, 0.10);

  if (sc.map_frame.empty()) throw core::ConfigError("map_frame", "must not be empty");
  if (!sc.directory.empty() || pnh.hasParam("map_name"))
  {
    const std::string bad = core::checkMapName(sc.name);
    if (!bad.empty()) throw core::ConfigError("map_name", bad);
  }
  if (p.queue_size < 1) throw core::ConfigError("queue_size", "must be >= 1");
  if (!(p.publish_period > 0.0)) throw core::ConfigError("publish_period", "must be > 0");
  if (!(sc.inspection.standoff >= 0.0) || !(sc.inspection.step > 0.0))
    throw core::ConfigError("inspection", "standoff must be >= 0 and step > 0");
  return p;
}

}  // namespace substation_perception
