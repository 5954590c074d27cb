/// \file
/// \brief Distance of every detected object from the organized cloud (the depth-estimation paper's
/// method and a robust one that survives overlapping boxes), and per-class proximity alerts.
///
/// ROS-free; the BoxDepth nodelet wraps it. See doc/box_depth.md for the methods and the figures.
#pragma once

#include "substation_perception/common/cloud_view.h"
#include "substation_perception/common/detection.h"

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace substation_perception
{
namespace core
{
enum class DepthMethod
{
  kRobust,  ///< the instance mask if there is one, else the depth mode that fills the box centre
  kPaper    ///< mean range of the nearest fraction of points in the central part of the box
};

/// \brief Parameters of estimateDepths(); defaults are the paper's where it gives them.
struct BoxDepthConfig
{
  DepthMethod method = DepthMethod::kRobust;
  int downsample = 1;             ///< ds: every ds-th row and column (the paper uses 8)
  double center_rate = 0.7;       ///< CR: central fraction of the box width and height used
  double nearest_fraction = 0.1;  ///< paper: the nearest 10 % of the points are averaged
  bool use_masks = true;          ///< robust: use the label image when the detection has mask pixels
  double bin_width = 0.02;        ///< robust: range histogram bin (m); 1024 at most, farther samples overflow
  double layer_fraction = 0.01;   ///< robust: a layer ends where the smoothed histogram falls below this x peak
  int min_points = 10;            ///< fewer valid points used than this: no_valid_points

  /// \brief Empty when usable, else the problem naming the field.
  std::string validate() const;
};

enum class DepthStatus
{
  kOk,
  kClipped,           ///< box partly outside the image: estimated on the part inside
  kMaskSizeMismatch,  ///< label image of another size than the cloud: estimated from the box alone
  kMaskEmpty,         ///< no pixel of this id in the box: estimated from the box alone
  kOutsideImage,      ///< box wholly outside the image: no estimate
  kZeroSize,          ///< box of zero width or height: no estimate
  kNoValidPoints      ///< fewer than min_points finite points: no estimate
};

/// \brief "ok", "clipped", ... (the status string of the ObjectDistance message).
const char* toString(DepthStatus status);

/// \brief The estimate for one detection. valid = a distance was computed (the first four statuses).
struct DepthResult
{
  DepthStatus status = DepthStatus::kOk;
  bool valid = false;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  ///< centroid of the used points (camera frame, m)
  float distance = 0.0f;  ///< range sqrt(x^2+y^2+z^2) of the used points (m): paper mean, robust median
  int n_points = 0;       ///< points used
  float spread = 0.0f;    ///< standard deviation of their ranges (m)
  bool used_mask = false;
};

/// \brief Per-frame estimator. Keeps scratch buffers between calls, so a frame allocates nothing
/// per point once the buffers have grown. Not thread-safe: one estimator per thread.
class BoxDepthEstimator
{
public:
  /// \brief Throws ConfigError when config.validate() fails.
  explicit BoxDepthEstimator(const BoxDepthConfig& config = BoxDepthConfig());
  void setConfig(const BoxDepthConfig& config);
  const BoxDepthConfig& config() const { return config_; }

  /// \brief One result per detection, in order. labels may be null (boxes only); a label view of
  /// another size than the cloud is ignored (status kMaskSizeMismatch on every valid result).
  std::vector<DepthResult> estimate(const CloudView& cloud, const LabelView* labels,
                                    const std::vector<Detection2D>& detections);

  /// \brief The estimate for one detection (the clipped box and mask rules as above).
  DepthResult estimateOne(const CloudView& cloud, const LabelView* labels, const Detection2D& detection);

private:
  /// Where the samples of the current box lie: sample (j, i) is pixel (u0 + j * ds, v0 + i * ds).
  struct Grid
  {
    int u0 = 0, v0 = 0, ds = 1, nu = 0, nv = 0;
  };
  void paper(const CloudView& cloud, const Grid& g, int n, float lo, float hi, DepthResult* out);
  void robust(const CloudView& cloud, const Grid& g, const int* center, const int* inner, int n, float lo, float hi,
              DepthResult* out);

  BoxDepthConfig config_;
  bool mask_layer_ = false;      ///< the samples are mask pixels (robust() keeps the whole connected layer)
  std::vector<float> ranges_;    ///< range of every sample of the box, row by row; NaN: invalid or not in the mask
  std::vector<float> selected_;  ///< paper: the ranges of the histogram bin that holds the k-th nearest
  std::vector<std::uint32_t> counts_;  ///< robust: four interleaved copies of the range histogram
};

/// \brief Per-class clearance table and hysteresis of the proximity alerts.
struct ProximityConfig
{
  std::map<std::string, double> clearance;  ///< class -> clearance (m); classes not listed raise no alert
  double hysteresis = 0.2;                  ///< an alert clears above clearance + hysteresis (m)
  int max_missed_frames = 30;               ///< an object unseen this many frames is forgotten (alert cleared)
  std::string validate() const;
};

/// \brief The six equipment classes of the depth-estimation paper.
const std::vector<std::string>& equipmentClasses();

/// \brief An alert entering or leaving.
struct ProximityEvent
{
  std::uint16_t id = 0;
  std::string class_name;
  float distance = 0.0f;  ///< last valid distance (m)
  float clearance = 0.0f;
  bool active = false;  ///< true: entered (object within clearance); false: left
  bool lost = false;    ///< left because the object was not seen for max_missed_frames
};

/// \brief Alert state per (class, id): enter below clearance, leave above clearance + hysteresis.
/// Invalid results do not change the state (no distance is not a safe distance).
class ProximityMonitor
{
public:
  explicit ProximityMonitor(const ProximityConfig& config = ProximityConfig());
  void setConfig(const ProximityConfig& config);
  /// \brief Clearance of a class, 0 when it has none.
  double clearanceOf(const std::string& class_name) const;
  /// \brief Updates the state with one frame's results; returns the events of this frame.
  std::vector<ProximityEvent> update(const std::vector<Detection2D>& detections,
                                     const std::vector<DepthResult>& results);
  bool active(std::uint16_t id, const std::string& class_name) const;

private:
  struct State
  {
    bool active = false;
    int missed = 0;
    float distance = 0.0f;
  };
  ProximityConfig config_;
  std::map<std::pair<std::string, std::uint16_t>, State> state_;
};

}  // namespace core
}  // namespace substation_perception
