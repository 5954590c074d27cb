/// \file
/// \brief makeSegmentation: a perfect label image degraded the way a segmentation network errs.
///
/// Order: drop detections, erode, dilate (into background only), shift, add false-positive blobs (on
/// background only), then report one Detection2D per id left in the image. Every random choice is a
/// counter-based draw of (seed, frame_index, id), so a frame's segmentation is reproducible.
#include "substation_perception/sim/segmentation.h"
#include "random.h"
#include "substation_perception/common/config_error.h"
#include "substation_perception/sim/renderer.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <map>
#include <stdexcept>

namespace substation_perception
{
namespace core
{
namespace
{
constexpr std::uint64_t kDropStream = 0x64726f70ULL;       // "drop"
constexpr std::uint64_t kFalsePositiveStream = 0x6670ULL;  // "fp"
constexpr int kMaxMorphologyPx = 100;
constexpr int kMaxFalsePositives = 1000;

struct IdBox
{
  int count = 0;
  int u0 = 0, v0 = 0, u1 = -1, v1 = -1;
};

/// Pixel count and bounding box of every id in the image, indexed by id.
std::vector<IdBox> boxesOf(const cv::Mat& labels)
{
  std::vector<IdBox> boxes;
  for (int v = 0; v < labels.rows; ++v)
  {
    const std::uint16_t* row = labels.ptr<std::uint16_t>(v);
    for (int u = 0; u < labels.cols; ++u)
    {
      const std::uint16_t id = row[u];
      if (id == 0) continue;
      if (boxes.size() <= id) boxes.resize(id + 1u);
      IdBox& b = boxes[id];
      if (b.count++ == 0)
      {
        b.u0 = b.u1 = u;
        b.v0 = b.v1 = v;
        continue;
      }
      b.u0 = std::min(b.u0, u);
      b.u1 = std::max(b.u1, u);
      b.v0 = std::min(b.v0, v);
      b.v1 = std::max(b.v1, v);
    }
  }
  return boxes;
}

/// The box grown by margin pixels, clipped to the image.
cv::Rect grown(const IdBox& b, int margin, const cv::Size& size)
{
  const cv::Rect r(b.u0 - margin, b.v0 - margin, b.u1 - b.u0 + 1 + 2 * margin, b.v1 - b.v0 + 1 + 2 * margin);
  return r & cv::Rect(0, 0, size.width, size.height);
}

cv::Mat disk(int radius)
{
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

void erodeAll(cv::Mat& labels, int radius)
{
  const std::vector<IdBox> boxes = boxesOf(labels);
  const cv::Mat kernel = disk(radius);
  for (std::size_t id = 1; id < boxes.size(); ++id)
  {
    if (boxes[id].count == 0) continue;
    // The margin keeps background around the mask, so only the image border (where OpenCV's default
    // border value counts as foreground) leaves a mask unshrunk: a mask cut by the border stays cut there.
    const cv::Rect r = grown(boxes[id], radius + 1, labels.size());
    cv::Mat roi = labels(r);
    const cv::Mat mask = roi == static_cast<int>(id);
    cv::Mat kept;
    cv::erode(mask, kept, kernel);
    roi.setTo(0, mask & ~kept);
  }
}

void dilateAll(cv::Mat& labels, int radius)
{
  const cv::Mat before = labels.clone();  // grow every mask from its own shape, not from a neighbour's growth
  const std::vector<IdBox> boxes = boxesOf(before);
  const cv::Mat kernel = disk(radius);
  for (std::size_t id = 1; id < boxes.size(); ++id)
  {
    if (boxes[id].count == 0) continue;
    const cv::Rect r = grown(boxes[id], radius + 1, labels.size());
    cv::Mat grown_mask;
    cv::dilate(before(r) == static_cast<int>(id), grown_mask, kernel);
    cv::Mat roi = labels(r);
    // Only background is claimed; where masks meet, the lower id (claimed first) wins.
    roi.setTo(static_cast<int>(id), grown_mask & (roi == 0));
  }
}

void shiftAll(cv::Mat& labels, int du, int dv)
{
  if (du == 0 && dv == 0) return;
  const cv::Mat before = labels.clone();
  labels.setTo(0);
  const cv::Rect image(0, 0, labels.cols, labels.rows);
  const cv::Rect target = cv::Rect(du, dv, labels.cols, labels.rows) & image;
  if (target.area() == 0) return;
  before(cv::Rect(target.x - du, target.y - dv, target.width, target.height)).copyTo(labels(target));
}

/// Removes each mask of the image with probability p (a draw of (key, id)).
void dropMasks(cv::Mat& image, std::uint64_t key, double p)
{
  const std::vector<IdBox> boxes = boxesOf(image);
  std::vector<std::uint8_t> dropped(boxes.size(), 0);
  for (std::size_t id = 1; id < boxes.size(); ++id)
    dropped[id] = boxes[id].count > 0 && sim_random::CounterRng(key, id).uniform() < p;
  for (int v = 0; v < image.rows; ++v)
  {
    std::uint16_t* row = image.ptr<std::uint16_t>(v);
    for (int u = 0; u < image.cols; ++u)
      if (row[u] != 0 && dropped[row[u]]) row[u] = 0;
  }
}

/// Paints one false-positive blob of id on background: an ellipse of random centre, axes in [smallest, largest)
/// and angle; one that would land mostly on real masks is moved (a few tries), so it shows as a detection.
/// Returns whether it was painted.
bool paintBlob(cv::Mat& image, sim_random::CounterRng& rng, int id, int smallest, int largest)
{
  const int width = image.cols, height = image.rows;
  for (int attempt = 0; attempt < 8; ++attempt)
  {
    const cv::Point centre(static_cast<int>(rng.uniform() * width), static_cast<int>(rng.uniform() * height));
    const cv::Size axes(smallest + static_cast<int>(rng.uniform() * (largest - smallest)),
                        smallest + static_cast<int>(rng.uniform() * (largest - smallest)));
    const double angle = 180.0 * rng.uniform();
    const int reach = std::max(axes.width, axes.height) + 1;
    const cv::Rect r =
        cv::Rect(centre.x - reach, centre.y - reach, 2 * reach + 1, 2 * reach + 1) & cv::Rect(0, 0, width, height);
    cv::Mat blob = cv::Mat::zeros(r.size(), CV_8UC1);
    cv::ellipse(blob, centre - r.tl(), axes, angle, 0.0, 360.0, cv::Scalar(255), cv::FILLED);
    cv::Mat roi = image(r);
    const cv::Mat free_part = blob & (roi == 0);
    const int free_pixels = cv::countNonZero(free_part);
    if (free_pixels == 0 || (4 * free_pixels < cv::countNonZero(blob) && attempt + 1 < 8)) continue;
    roi.setTo(id, free_part);
    return true;
  }
  return false;
}

/// False positives: up to count ellipses of a random catalog class (draws of (key, k)), ids above every true id
/// (max_id) and every id in the image, painted on background. Returns the class and score of each one painted.
std::map<std::uint16_t, std::pair<std::string, float>> addFalsePositives(cv::Mat& image, const Catalog& catalog,
                                                                         int count, std::uint64_t key, int max_id)
{
  std::map<std::uint16_t, std::pair<std::string, float>> false_positives;
  const std::vector<IdBox> present = boxesOf(image);
  for (std::size_t id = 1; id < present.size(); ++id)
    if (present[id].count > 0) max_id = std::max(max_id, static_cast<int>(id));
  std::vector<std::string> classes;
  for (const auto& c : catalog.classes()) classes.push_back(c.first);
  const int width = image.cols, height = image.rows;
  const int smallest = std::max(2, std::min(width, height) / 40);
  const int largest = std::max(smallest + 1, std::min(width, height) / 6);
  for (int k = 0; k < count && max_id + 1 + k <= 65535; ++k)
  {
    sim_random::CounterRng rng(key, static_cast<std::uint64_t>(k));
    const int id = max_id + 1 + k;
    const std::string& class_name =
        classes[std::min(classes.size() - 1, static_cast<std::size_t>(rng.uniform() * classes.size()))];
    const float score = static_cast<float>(0.5 + 0.4 * rng.uniform());
    if (paintBlob(image, rng, id, smallest, largest))
      false_positives[static_cast<std::uint16_t>(id)] = std::make_pair(class_name, score);
  }
  return false_positives;
}

/// One Detection2D per id left in the image: its bounding box, and the class and score of the false positive or of
/// the ground truth ("unknown", score 1, for an id of neither).
std::vector<Detection2D> detectionsIn(const cv::Mat& image, const std::map<std::uint16_t, std::string>& class_of,
                                      const std::map<std::uint16_t, std::pair<std::string, float>>& false_positives)
{
  std::vector<Detection2D> detections;
  const std::vector<IdBox> boxes = boxesOf(image);
  for (std::size_t id = 1; id < boxes.size(); ++id)
  {
    if (boxes[id].count == 0) continue;
    Detection2D d;
    d.id = static_cast<std::uint16_t>(id);
    const auto fp = false_positives.find(d.id);
    if (fp != false_positives.end())
    {
      d.class_name = fp->second.first;
      d.score = fp->second.second;
    }
    else
    {
      const auto known = class_of.find(d.id);
      d.class_name = known != class_of.end() ? known->second : kUnknownClass;
      d.score = 1.0f;
    }
    d.roi_x = boxes[id].u0;
    d.roi_y = boxes[id].v0;
    d.roi_width = boxes[id].u1 - boxes[id].u0 + 1;
    d.roi_height = boxes[id].v1 - boxes[id].v0 + 1;
    detections.push_back(d);
  }
  return detections;
}

/// Splits "field: problem" as SegmentationDegradation::validate() words it.
ConfigError segmentationError(const std::string& message)
{
  const std::size_t colon = message.find(": ");
  if (colon == std::string::npos) return ConfigError("segmentation", message);
  return ConfigError("segmentation." + message.substr(0, colon), message.substr(colon + 2));
}
}  // namespace

std::string SegmentationDegradation::validate() const
{
  if (erode_px < 0 || erode_px > kMaxMorphologyPx) return "erode_px: must be in [0, 100]";
  if (dilate_px < 0 || dilate_px > kMaxMorphologyPx) return "dilate_px: must be in [0, 100]";
  if (!(drop_probability >= 0.0 && drop_probability <= 1.0)) return "drop_probability: must be in [0, 1]";
  if (false_positives < 0 || false_positives > kMaxFalsePositives) return "false_positives: must be in [0, 1000]";
  return std::string();
}

std::vector<Detection2D> makeSegmentation(
    std::uint16_t* labels, int width, int height,
    const std::vector<GroundTruthBox, Eigen::aligned_allocator<GroundTruthBox>>& truth,
    const SegmentationDegradation& degradation, const Catalog& catalog, std::uint64_t seed, std::uint64_t frame_index)
{
  const std::string problem = degradation.validate();
  if (!problem.empty()) throw segmentationError(problem);
  if (labels == nullptr || width <= 0 || height <= 0)
    throw std::invalid_argument("makeSegmentation: empty label image");
  cv::Mat image(height, width, CV_16UC1, labels);  // wraps the caller's buffer: edits happen in place

  std::map<std::uint16_t, std::string> class_of;
  int max_id = 0;
  for (const GroundTruthBox& box : truth)
  {
    class_of[box.instance_id] = box.class_name;
    max_id = std::max(max_id, static_cast<int>(box.instance_id));
  }

  if (degradation.drop_probability > 0.0)
    dropMasks(image, sim_random::frameKey(seed, frame_index, kDropStream), degradation.drop_probability);
  if (degradation.erode_px > 0) erodeAll(image, degradation.erode_px);
  if (degradation.dilate_px > 0) dilateAll(image, degradation.dilate_px);
  shiftAll(image, degradation.shift_u_px, degradation.shift_v_px);
  std::map<std::uint16_t, std::pair<std::string, float>> false_positives;
  if (degradation.false_positives > 0 && !catalog.empty())
    false_positives = addFalsePositives(image, catalog, degradation.false_positives,
                                        sim_random::frameKey(seed, frame_index, kFalsePositiveStream), max_id);
  return detectionsIn(image, class_of, false_positives);
}

}  // namespace core
}  // namespace substation_perception
