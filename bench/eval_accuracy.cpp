// eval_accuracy: the cuboid chain against the simulator's ground truth, by category, with success
// fractions; the same views through a paper-like configuration for comparison; and the scenes of
// config/scenes/*.yaml along their camera paths.
//
//   eval_accuracy [--views N] [--scene-frames N] [--stride S] [--refit-sample N] [--isotropic-refit]
//                 [--no-baseline]
//   eval_accuracy --hard [--views N] [--no-baseline] [--upright-tolerance DEG]
//   --upright: the first tables with ~upright (up from the camera pose, as tf gives it)
//
// N views per catalog class and category (default 30). A fit succeeds when it names the right face and is
// within 2 % of the range and 2 degrees (modulo the box symmetries). --hard: issue 14's harder category set
// instead (default 60 views per class: 300 per category), success within 1 % of the range and 2 degrees, with
// the covariance's coverage of the true error.
#include "sim_eval_support.h"  // shared with test_sim_accuracy
#include "substation_perception/sim/scene.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#ifndef SP_SOURCE_DIR
#define SP_SOURCE_DIR "."
#endif

namespace sp = substation_perception::core;
using namespace sp::sim_eval;

namespace
{
/// The paper's pipeline as far as configuration gets there: no erosion or depth gate, one plane with a fixed
/// 10 mm band and a plain least-squares refit, the minimum-area rectangle of all inliers without edge
/// refinement or bias correction, no cut sides (faces always taken as whole).
sp::CuboidPipelineConfig paperLike()
{
  sp::CuboidPipelineConfig c;
  c.mask_crop.erode_px = 0;
  c.mask_crop.depth_gating = false;
  c.plane_segmentation.max_planes = 1;
  c.plane_segmentation.distance_threshold = 0.010;
  c.plane_segmentation.threshold_grows_with_range = false;
  c.plane_segmentation.refit_iterations = 1;
  c.plane_segmentation.refit_band_scale = 1.0;
  c.axis_search.refine_edges = false;
  c.axis_search.pixel_bias_px = 0.0;
  c.axis_search.cut_fraction = 1.0;
  c.cuboid_pose.partial_tolerance_rel = 0.99;
  return c;
}

void header()
{
  std::printf("%-22s %-9s %6s %7s %7s %8s | %8s %7s %8s %8s | %7s %7s\n", "category", "config", "views", "fitted",
              "face%", "success%", "t_med mm", "t/rng %", "t_p90 mm", "t<=2m mm", "r_med", "r_p90");
}

void hardHeader()
{
  std::printf("%-20s %-9s %5s %6s %6s %7s %7s | %7s %6s %6s | %8s %6s | %9s %9s\n", "category", "config", "views",
              "fitted", "face%", "succ1%", "succ2%", "t_med", "r_med", "r_p90", "badface%", "ambig%", "cov2s t/r",
              "infl t/r");
}

void hardRow(const char* name, const char* config, const Summary& s)
{
  std::printf("%-20s %-9s %5d %6d %6.1f %7.1f %7.1f | %7.1f %6.2f %6.2f | %8.1f %6.1f | %4.0f/%-4.0f %4.1f/%-4.1f\n",
              name, config, s.views, s.fitted, 100.0 * s.faceRate(), 100.0 * s.strictRate(), 100.0 * s.successRate(),
              1000.0 * median(s.t), median(s.r), percentile(s.r, 0.9),
              s.fitted ? 100.0 * s.wrong_face_unflagged / s.fitted : 0.0,
              s.fitted ? 100.0 * s.ambiguous / s.fitted : 0.0, 100.0 * Summary::coverage(s.t_maha),
              100.0 * Summary::coverage(s.r_maha), Summary::inflation(s.t_maha), Summary::inflation(s.r_maha));
}

/// Issue 14's harder set: views per class (the near-cubic category shares them out over its two classes).
int runHard(int views, bool baseline, const sp::Catalog& base, const sp::CuboidPipelineConfig& ours,
            const sp::CuboidPipelineConfig& paper, double upright_tolerance_deg)
{
  sp::CuboidPipelineConfig upright = ours;
  upright.cuboid_pose.upright = true;  // up from the camera pose, as tf gives it
  if (upright_tolerance_deg > 0.0) upright.cuboid_pose.upright_tolerance_deg = upright_tolerance_deg;
  const sp::Catalog catalog = withNearCubicClasses(base);
  std::printf(
      "Harder set (issue 14): success within 1 %% of the range and 2 deg (succ2%%: within 2 %%, the table above's); "
      "badface%% = a wrong face reported as whole and not ambiguous; ambig%% = fits flagged ambiguous; cov2s = "
      "right-face fits whose error is within the reported 2 "
      "sigma (3-D Mahalanobis <= 2.83; target >= 90 %%), infl = how many times too large the covariance is on the "
      "median (1 = calibrated; target <= 3).\n\n");
  hardHeader();
  std::uint64_t first = 100000;
  for (const Category category : hardCategories())
  {
    Summary s_ours, s_up, s_paper, s_track;
    // Where one frame's sides may fit several faces, the same view after an earlier frame of the box (its track).
    const bool tracked =
        category == Category::kOccluded || category == Category::kCutByBorder || category == Category::kNearCubic;
    std::vector<std::string> classes;
    for (const auto& c : catalog.classes())
      if (nearCubicClass(c.first) == (category == Category::kNearCubic)) classes.push_back(c.first);
    const int per_class = category == Category::kNearCubic ? (5 * views + 1) / 2 : views;
    std::uint64_t seed = first;
    for (const std::string& c : classes)
    {
      int kept = 0;
      for (int tries = 0; kept < per_class && tries < 6 * per_class; ++tries, ++seed)
      {
        const ViewSpec v = makeView(category, c, catalog, seed);
        const ViewResult r = evaluateView(v, catalog, ours);
        if (!r.rendered) continue;
        if (wholeViewCategory(category) == r.cut_by_border) continue;  // not the category it was meant for
        if (category == Category::kOccluded && (r.hidden_share < 0.2 || r.hidden_share > 0.6)) continue;
        ++kept;
        s_ours.add(r);
        s_up.add(evaluateView(v, catalog, upright));
        if (baseline) s_paper.add(evaluateView(v, catalog, paper));
        if (tracked) s_track.add(evaluateAfter(earlierView(v, category == Category::kNearCubic), v, catalog, upright));
      }
    }
    first = seed + 1000;
    hardRow(categoryName(category), "ours", s_ours);
    hardRow("", "upright", s_up);
    if (tracked) hardRow("", "+ track", s_track);
    if (baseline) hardRow("", "paper-like", s_paper);
  }
  return 0;
}

void row(const char* name, const char* config, const Summary& s)
{
  std::printf("%-22s %-9s %6d %7d %7.1f %8.1f | %8.1f %7.2f %8.1f %8.1f | %7.2f %7.2f\n", name, config, s.views,
              s.fitted, 100.0 * s.faceRate(), 100.0 * s.successRate(), 1000.0 * median(s.t), 100.0 * median(s.t_rel),
              1000.0 * percentile(s.t, 0.9), 1000.0 * median(s.t_near), median(s.r), percentile(s.r, 0.9));
}
}  // namespace

int main(int argc, char** argv)
{
  int views = 30, scene_frames = 40, stride = sp::MaskCropConfig().stride;
  int refit_sample = sp::PlaneSegmentationConfig().refit_sample_size;
  bool isotropic_refit = false;  // the refit's orthogonal regression instead of the noise along the view ray
  bool baseline = true, hard = false;
  bool views_given = false;
  double upright_tolerance = 0.0;
  bool upright = false;  // --upright: "ours" with ~upright and up from the camera pose
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--hard"))
    {
      hard = true;
      continue;
    }
    if (!std::strcmp(argv[i], "--upright"))
    {
      upright = true;
      continue;
    }
    if (!std::strcmp(argv[i], "--upright-tolerance") && i + 1 < argc)
    {
      upright_tolerance = std::atof(argv[++i]);
      continue;
    }
    if (!std::strcmp(argv[i], "--views") && i + 1 < argc)
    {
      views = std::atoi(argv[++i]);
      views_given = true;
    }
    else if (!std::strcmp(argv[i], "--scene-frames") && i + 1 < argc)
      scene_frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--stride") && i + 1 < argc)
      stride = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--refit-sample") && i + 1 < argc)
      refit_sample = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-baseline"))
      baseline = false;
    else if (!std::strcmp(argv[i], "--isotropic-refit"))
      isotropic_refit = true;
    else
    {
      std::fprintf(
          stderr,
          "usage: %s [--hard [--upright-tolerance DEG]] [--upright] [--views N] [--scene-frames N] [--stride S] "
          "[--refit-sample N] [--isotropic-refit] [--no-baseline]\n",
          argv[0]);
      return 2;
    }
  }
  const sp::Catalog catalog = sp::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
  sp::CuboidPipelineConfig ours;
  ours.mask_crop.stride = stride;
  ours.plane_segmentation.refit_sample_size = refit_sample;
  ours.plane_segmentation.noise_along_ray = !isotropic_refit;
  ours.cuboid_pose.upright = upright;
  const sp::CuboidPipelineConfig paper = paperLike();
  if (hard) return runHard(views_given ? views : 60, baseline, catalog, ours, paper, upright_tolerance);
  std::printf(
      "Simulated D435-like camera 640x480 (fx 615), stereo depth noise 2.6 mm at 1 m growing with z^2; %d views "
      "per class (%zu classes) and category.\nsuccess = right face, translation <= 2 %% of range and rotation "
      "<= 2 deg (modulo box symmetries). Rotation in degrees. MaskCrop stride %d, refit sample %d.\n\n",
      views, catalog.classes().size(), stride, refit_sample);
  header();
  const Category categories[] = {Category::kFullyVisible, Category::kAdjacent, Category::kCorner, Category::kPartial,
                                 Category::kDegradedMask};
  std::uint64_t first = 1;
  for (const Category category : categories)
  {
    Summary s_ours, s_paper;
    std::uint64_t seed = first;
    for (const auto& c : catalog.classes())
    {
      for (int i = 0; i < views; ++i, ++seed)
      {
        const ViewSpec v = makeView(category, c.first, catalog, seed);
        const ViewResult r = evaluateView(v, catalog, ours);
        if (category != Category::kPartial && r.cut_by_border) continue;
        s_ours.add(r);
        if (baseline) s_paper.add(evaluateView(v, catalog, paper));
      }
    }
    first = seed + 1000;
    row(categoryName(category), "ours", s_ours);
    if (baseline) row("", "paper-like", s_paper);
    if (category == Category::kPartial)
      std::printf("%-22s flagged partial: %d of %d fitted\n", "", s_ours.partial, s_ours.fitted);
  }

  std::printf(
      "\nScenes of config/scenes along their camera paths (%d frames each; boxes with >= 2000 pixels; "
      "'whole' = not cut by the image border):\n",
      scene_frames);
  header();
  for (const char* name : {"single_box", "cabinet_row", "substation_bay"})
  {
    const std::string path = std::string(SP_SOURCE_DIR) + "/config/scenes/" + name + ".yaml";
    sp::Scene scene;
    try
    {
      scene = sp::loadScene(path);
    }
    catch (const std::exception& e)
    {
      std::printf("%s: %s\n", name, e.what());
      continue;
    }
    const sp::SceneRenderer renderer(scene, sp::CameraIntrinsics(), sp::DepthNoiseModel(), 3);
    Summary near, far, cut;
    std::vector<double> ms;
    const double max_range = sp::DepthNoiseModel().max_range_m;
    for (int f = 0; f < scene_frames; ++f)
    {
      const double t = scene.camera_path.duration() * f / scene_frames;
      const Eigen::Isometry3d T = scene.camera_path.poseAt(t);
      sp::CuboidPipelineConfig c = ours;
      if (c.cuboid_pose.upright) c.cuboid_pose.up = T.linear().transpose() * Eigen::Vector3d::UnitZ();  // tf's up
      const std::vector<ViewResult> results =
          scoreFrame(renderer, T, static_cast<std::uint64_t>(f), sp::SegmentationDegradation(), scene.catalog, c, 2000);
      for (const ViewResult& r : results)
      {
        if (r.range > max_range) continue;  // beyond the sensor: no valid point, not a failure of the chain
        (r.cut_by_border ? cut : (r.range <= 4.0 ? near : far)).add(r);
      }
      if (!results.empty()) ms.push_back(results.front().chain_ms);
    }
    row((std::string(name) + " whole<=4m").c_str(), "ours", near);
    row((std::string(name) + " whole>4m").c_str(), "ours", far);
    row((std::string(name) + " cut").c_str(), "ours", cut);
    std::printf("%-22s chain %.2f ms median per frame (this machine, not a benchmark)\n", "", median(ms));
  }
  return 0;
}
