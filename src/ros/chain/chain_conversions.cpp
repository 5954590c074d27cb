#include "substation_perception/ros/chain/chain_conversions.h"

#include "substation_perception/ros/common/conversions.h"

namespace substation_perception
{
namespace
{
geometry_msgs::Point toPoint(const Eigen::Vector3d& v)
{
  geometry_msgs::Point p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}
geometry_msgs::Vector3 toVector(const Eigen::Vector3d& v)
{
  geometry_msgs::Vector3 p;
  p.x = v.x();
  p.y = v.y();
  p.z = v.z();
  return p;
}
Eigen::Vector3d fromPoint(const geometry_msgs::Point& p)
{
  return Eigen::Vector3d(p.x, p.y, p.z);
}
Eigen::Vector3d fromVector(const geometry_msgs::Vector3& p)
{
  return Eigen::Vector3d(p.x, p.y, p.z);
}
}  // namespace

std::string statusText(core::FitStatus status, const std::string& message)
{
  if (status == core::FitStatus::kOk) return std::string();
  return std::string(core::toString(status)) + (message.empty() ? "" : ": " + message);
}

std::vector<int> toIndices(const std::vector<std::uint32_t>& indices)
{
  return std::vector<int>(indices.begin(), indices.end());
}

std::vector<std::uint32_t> toIndexMsg(const std::vector<int>& indices)
{
  return std::vector<std::uint32_t>(indices.begin(), indices.end());
}

core::Detection2D fromDetectionMsg(const Detection& msg)
{
  core::Detection2D d;
  d.id = msg.id;
  d.class_name = msg.class_name;
  d.score = msg.score;
  d.roi_x = static_cast<int>(msg.roi.x_offset);
  d.roi_y = static_cast<int>(msg.roi.y_offset);
  d.roi_width = static_cast<int>(msg.roi.width);
  d.roi_height = static_cast<int>(msg.roi.height);
  return d;
}

Segment toSegmentMsg(const Detection& detection, const core::MaskCropResult& crop)
{
  Segment s;
  s.id = detection.id;
  s.class_name = detection.class_name;
  s.score = detection.score;
  s.indices = toIndexMsg(crop.indices);
  s.dominant_depth = crop.dominant_depth;
  s.depth_min = crop.depth_min;
  s.depth_max = crop.depth_max;
  s.mask_pixels = static_cast<std::uint32_t>(crop.mask_pixels);
  s.gated_points = static_cast<std::uint32_t>(crop.gated_points);
  s.roi.x_offset = static_cast<std::uint32_t>(crop.roi_x);
  s.roi.y_offset = static_cast<std::uint32_t>(crop.roi_y);
  s.roi.width = static_cast<std::uint32_t>(crop.roi_width);
  s.roi.height = static_cast<std::uint32_t>(crop.roi_height);
  s.touches_border = {{crop.touches_left, crop.touches_top, crop.touches_right, crop.touches_bottom}};
  s.status = statusText(crop.status, crop.message);
  return s;
}

FacePlane toFacePlaneMsg(const core::PlaneFace& face)
{
  FacePlane m;
  m.normal = toVector(face.normal);
  m.offset = face.offset;
  m.centroid = toPoint(face.centroid);
  m.inlier_indices = toIndexMsg(face.inliers);
  m.rms_residual = static_cast<float>(face.rms);
  m.inlier_ratio = static_cast<float>(face.inlier_ratio);
  return m;
}

core::PlaneFace fromFacePlaneMsg(const FacePlane& m)
{
  core::PlaneFace face;
  face.normal = fromVector(m.normal);
  face.offset = m.offset;
  face.centroid = fromPoint(m.centroid);
  face.inliers = toIndices(m.inlier_indices);
  face.rms = m.rms_residual;
  face.inlier_ratio = m.inlier_ratio;
  return face;
}

// The core's Bound and the messages' BOUND_* constants are one numbering.
static_assert(static_cast<int>(core::Bound::kEdge) == Cuboid::BOUND_EDGE &&
                  static_cast<int>(core::Bound::kFold) == Cuboid::BOUND_FOLD &&
                  static_cast<int>(core::Bound::kOccluded) == Cuboid::BOUND_OCCLUDED &&
                  static_cast<int>(core::Bound::kBorder) == Cuboid::BOUND_BORDER &&
                  static_cast<int>(core::Bound::kFace) == Cuboid::BOUND_FACE &&
                  static_cast<int>(core::Bound::kUnseen) == Cuboid::BOUND_UNSEEN &&
                  static_cast<int>(Cuboid::BOUND_BORDER) == FaceRectangle::BOUND_BORDER &&
                  static_cast<int>(Cuboid::BOUND_OCCLUDED) == FaceRectangle::BOUND_OCCLUDED,
              "Bound numbering differs from Cuboid.msg / FaceRectangle.msg");

FaceRectangle toFaceRectangleMsg(const core::FaceRectangle& r)
{
  FaceRectangle m;
  m.center = toPoint(r.center);
  m.axis_u = toVector(r.axis_u);
  m.axis_v = toVector(r.axis_v);
  m.normal = toVector(r.normal);
  m.extent_u = static_cast<float>(r.extents.x());
  m.extent_v = static_cast<float>(r.extents.y());
  for (int i = 0; i < 5; ++i) m.key_points[i] = toPoint(r.key_points[i]);
  for (int i = 0; i < 4; ++i)
  {
    m.corners[i] = toPoint(r.corners[i]);
    m.side_cut[i] = r.side_cut[i];
    m.side_bound[i] = static_cast<std::uint8_t>(r.side_bound[i]);
    m.side_support[i] = static_cast<std::uint32_t>(r.side_support[i]);
  }
  m.edge_rms = static_cast<float>(r.edge_rms);
  m.fill_ratio = static_cast<float>(r.fill_ratio);
  m.n_inliers = static_cast<std::uint32_t>(r.n_inliers);
  m.plane_rms = static_cast<float>(r.plane_rms);
  m.pixel_size_m = static_cast<float>(r.pixel_size_m);
  m.status = statusText(r.status, r.message);
  return m;
}

core::FaceRectangle fromFaceRectangleMsg(const FaceRectangle& m)
{
  core::FaceRectangle r;
  r.status = m.status.empty() ? core::FitStatus::kOk : core::FitStatus::kDegenerate;
  r.message = m.status;
  r.center = fromPoint(m.center);
  r.axis_u = fromVector(m.axis_u);
  r.axis_v = fromVector(m.axis_v);
  r.normal = fromVector(m.normal);
  r.extents = Eigen::Vector2d(m.extent_u, m.extent_v);
  for (int i = 0; i < 5; ++i) r.key_points[i] = fromPoint(m.key_points[i]);
  for (int i = 0; i < 4; ++i)
  {
    r.corners[i] = fromPoint(m.corners[i]);
    r.side_cut[i] = m.side_cut[i];
    // A message from before side_bound (all 0) or out of range: the side_cut it does carry.
    r.side_bound[i] = m.side_bound[i] >= FaceRectangle::BOUND_EDGE && m.side_bound[i] <= FaceRectangle::BOUND_BORDER
                          ? static_cast<core::Bound>(m.side_bound[i])
                          : (m.side_cut[i] ? core::Bound::kOccluded : core::Bound::kEdge);
    r.side_support[i] = static_cast<int>(m.side_support[i]);
  }
  r.edge_rms = m.edge_rms;
  r.fill_ratio = m.fill_ratio;
  r.n_inliers = static_cast<int>(m.n_inliers);
  r.plane_rms = m.plane_rms;
  r.pixel_size_m = m.pixel_size_m;
  return r;
}

Cuboid toCuboidMsg(const core::CuboidEstimate& e, std::uint16_t id, const std::string& class_name, float score,
                   std::uint32_t n_points)
{
  Cuboid c;
  c.id = id;
  c.class_name = class_name;
  c.score = score;
  c.pose.pose = toPoseMsg(e.pose());
  for (int i = 0; i < 36; ++i) c.pose.covariance[i] = e.covariance[i];
  c.dimensions.x = e.dimensions.x();
  c.dimensions.y = e.dimensions.y();
  c.dimensions.z = e.dimensions.z();
  c.face = e.face;
  c.faces_used = static_cast<std::uint8_t>(e.faces_used);
  c.partial = e.partial;
  for (int i = 0; i < 6; ++i) c.box_bounds[i] = static_cast<std::uint8_t>(e.box_bounds[i]);
  c.ambiguous = e.ambiguous;
  c.face_margin = static_cast<float>(e.face_margin);
  c.decided = e.decided;
  c.face_from_track = e.face_from_track;
  c.dimensions_known = e.known_class;
  c.dimension_error = static_cast<float>(e.dimension_mismatch);
  c.fill_ratio = static_cast<float>(e.fill_ratio);
  c.rms_residual = static_cast<float>(e.rms_residual);
  c.n_points = n_points;
  c.n_inliers = static_cast<std::uint32_t>(e.n_inliers);
  return c;
}

}  // namespace substation_perception
