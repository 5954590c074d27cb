// eval_segmentation: the DepthSegmenter against ground truth. On the scenes of config/scenes along their camera
// paths: recall and precision of the enclosures (mask IoU >= 0.5), class right, and the cuboid chain's accuracy
// through these masks next to the same frames through the ground-truth masks. On the real scenes of
// ../shared/data/boxes: IoU per labelled instance.
//
//   eval_segmentation [--frames N] [--scene NAME]... [--no-chain] [--no-real] [--no-colour] [--cell-px N]
//                     [--dump DIR] [--verbose]
//
// --dump writes truth and prediction side by side per frame; --verbose prints every prediction, every class
// given to an enclosure found, and why each enclosure missed was missed.
// An enclosure counts for recall when it has >= 2000 visible pixels and its centre is within 4 m.
#include "class_visibility.h"
#include "segmentation_score.h"
#include "sim_eval_support.h"
#include "substation_perception/io/scene_folder.h"
#include "substation_perception/segment/depth_segmenter.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#ifndef SP_SOURCE_DIR
#define SP_SOURCE_DIR "."
#endif
#ifndef SP_SHARED_DIR
#define SP_SHARED_DIR "../shared"
#endif

namespace sp = substation_perception::core;
using namespace sp::sim_eval;
using sp::seg_eval::otherClassesThatFit;
using sp::seg_eval::OverlapTable;
using sp::seg_eval::visibleExtent;

namespace
{
struct Tally
{
  int frames = 0, eligible = 0, found = 0, predicted = 0, predicted_catalog = 0, true_positive = 0,
      true_positive_catalog = 0, class_right = 0, class_known = 0, told = 0, told_right = 0;
  std::vector<double> iou, ms;
};

void printTally(const std::string& name, const Tally& t)
{
  std::printf("%-16s %6d %8d %7.1f %9.1f %9.1f %7.1f %7.1f %4d %8.2f %7.2f\n", name.c_str(), t.frames, t.eligible,
              t.eligible ? 100.0 * t.found / t.eligible : 0.0,
              t.predicted_catalog ? 100.0 * t.true_positive_catalog / t.predicted_catalog : 0.0,
              t.predicted ? 100.0 * t.true_positive / t.predicted : 0.0,
              t.class_known ? 100.0 * t.class_right / t.class_known : 0.0, t.told ? 100.0 * t.told_right / t.told : 0.0,
              t.told, median(t.iou), median(t.ms));
}

void chainRow(const char* name, const char* masks, const Summary& s)
{
  std::printf("%-16s %-7s %6d %7d %7.1f %8.1f | %8.1f %8.1f | %7.2f %7.2f\n", name, masks, s.views, s.fitted,
              100.0 * s.faceRate(), 100.0 * s.successRate(), 1000.0 * median(s.t), 1000.0 * percentile(s.t, 0.9),
              median(s.r), percentile(s.r, 0.9));
}

/// Ground truth (left) and prediction (right), each label a colour over the depth in grey, for looking at.
void dump(const std::string& path, const std::vector<float>& points, const std::vector<std::uint16_t>& truth,
          const std::vector<std::uint16_t>& predicted, int width, int height)
{
  cv::Mat out(height, 2 * width, CV_8UC3);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
    {
      const int i = v * width + u;
      const float z = points[4 * static_cast<std::size_t>(i) + 2];
      const int grey = std::isfinite(z) ? std::max(0, 255 - static_cast<int>(z * 40.0f)) : 0;
      for (int side = 0; side < 2; ++side)
      {
        const std::uint16_t l = side == 0 ? truth[static_cast<std::size_t>(i)] : predicted[static_cast<std::size_t>(i)];
        cv::Vec3b c(grey / 2, grey / 2, grey / 2);
        if (l) c = cv::Vec3b((l * 67) % 200 + 55, (l * 131) % 200 + 55, (l * 29) % 200 + 55);
        out.at<cv::Vec3b>(v, side * width + u) = c;
      }
    }
  cv::imwrite(path, out);
}

}  // namespace

int main(int argc, char** argv)
{
  int frames = 40;
  bool chain = true, real = true;
  std::string dump_dir;
  bool use_colour = true, verbose = false;
  sp::DepthSegmenterConfig seg_config;
  std::vector<std::string> scenes;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc)
      scenes.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-chain"))
      chain = false;
    else if (!std::strcmp(argv[i], "--cell-px") && i + 1 < argc)
    {
      // A coarser grid: the windows keep their size in pixels, the smallest face its area.
      const int c = std::atoi(argv[++i]);
      for (int& r : seg_config.normal_radius_cells) r = std::max(1, r * seg_config.cell_px / c);
      seg_config.min_face_cells = seg_config.min_face_cells * seg_config.cell_px * seg_config.cell_px / (c * c);
      seg_config.cell_px = c;
    }
    else if (!std::strcmp(argv[i], "--dump") && i + 1 < argc)
      dump_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--verbose"))
      verbose = true;
    else if (!std::strcmp(argv[i], "--no-colour"))
      use_colour = false;
    else if (!std::strcmp(argv[i], "--no-real"))
      real = false;
    else
    {
      std::fprintf(stderr,
                   "usage: %s [--frames N] [--scene NAME]... [--no-chain] [--no-real] [--dump DIR] [--cell-px N] "
                   "[--no-colour]\n",
                   argv[0]);
      return 2;
    }
  }
  if (scenes.empty()) scenes = {"single_box", "cabinet_row", "substation_bay", "equipment_yard"};

  std::printf(
      "DepthSegmenter on the simulated scenes (%d frames each along the camera path; recall over enclosures "
      "with >= 2000 px within 4 m; a match is mask IoU >= 0.5)\n",
      frames);
  std::printf("%-16s %6s %8s %7s %9s %9s %7s %7s %4s %8s %7s\n", "scene", "frames", "eligible", "recall%", "prec_cat%",
              "prec_all%", "class%", "told%", "told", "IoU_med", "ms_med");
  struct ChainRows
  {
    std::string name;
    Summary truth, depth;
  };
  std::vector<ChainRows> chain_rows;
  Tally all;
  const sp::Catalog full_catalog = sp::Catalog::load(std::string(SP_SOURCE_DIR) + "/config/catalog.yaml");
  for (const std::string& name : scenes)
  {
    sp::Scene scene;
    try
    {
      scene = sp::loadScene(std::string(SP_SOURCE_DIR) + "/config/scenes/" + name + ".yaml");
    }
    catch (const std::exception& e)
    {
      std::printf("%s: %s\n", name.c_str(), e.what());
      continue;
    }
    const sp::CameraIntrinsics camera;
    const sp::SceneRenderer renderer(scene, camera, sp::DepthNoiseModel(), 3);
    // The whole catalog, not only the classes this scene uses: the segmenter must tell them apart.
    sp::DepthSegmenter segmenter(seg_config, full_catalog);
    const int n = camera.width * camera.height;
    std::vector<float> points(4 * static_cast<std::size_t>(n));
    std::vector<std::uint16_t> labels(static_cast<std::size_t>(n));
    Tally t;
    ChainRows rows;
    rows.name = name;
    std::set<std::uint16_t> enclosure_ids;
    for (const sp::SceneObject* o : scene.enclosures()) enclosure_ids.insert(o->instance_id);
    for (int f = 0; f < frames; ++f)
    {
      const Eigen::Isometry3d T = scene.camera_path.poseAt(scene.camera_path.duration() * f / frames);
      sp::FrameBuffers buffers;
      buffers.points = points.data();
      buffers.labels = labels.data();
      renderer.render(T, static_cast<std::uint64_t>(f), buffers);
      const auto truth = renderer.groundTruth(T, labels.data());
      const sp::CloudView cloud = sp::CloudView::packedXyz(points.data(), camera.width, camera.height);
      sp::DepthSegmenterStats stats;
      // Up in the camera frame, as a nodelet gets it from tf (the map's z).
      sp::InstanceMasks masks =
          segmenter.segment(cloud, &stats, T.linear().transpose() * Eigen::Vector3d::UnitZ(),
                            use_colour ? sp::CloudColour::packedRgb(points.data(), camera.width) : sp::CloudColour());
      ++t.frames;
      t.ms.push_back(stats.ms);
      if (!dump_dir.empty())
        dump(dump_dir + "/" + name + "_" + std::to_string(f) + ".png", points, labels, masks.labels, camera.width,
             camera.height);
      const OverlapTable table(masks.labels.data(), labels.data(), n);
      std::map<std::uint16_t, std::uint16_t> truth_of;  // predicted id -> enclosure id
      for (const auto& m : table.match(0.5))
        if (enclosure_ids.count(m.truth)) truth_of[m.predicted] = m.truth;
      if (verbose)
        for (const sp::Detection2D& d : masks.detections)
          std::printf("frame %d pred %u %s %.2f roi %d %d %d %d match %u\n", f, d.id, d.class_name.c_str(), d.score,
                      d.roi_x, d.roi_y, d.roi_width, d.roi_height, truth_of.count(d.id) ? truth_of[d.id] : 0);
      for (const sp::Detection2D& d : masks.detections)
      {
        const bool catalog_class = d.class_name != "unknown";
        ++t.predicted;
        if (catalog_class) ++t.predicted_catalog;
        if (!truth_of.count(d.id)) continue;
        ++t.true_positive;
        if (catalog_class) ++t.true_positive_catalog;
      }
      for (const sp::GroundTruthBox& gt : truth)
      {
        if (gt.visible_pixels < 2000 || gt.T_cam_box.translation().norm() > 4.0) continue;
        ++t.eligible;
        if (verbose)
        {
          bool hit = false;
          for (const auto& entry : truth_of) hit = hit || entry.second == gt.instance_id;
          if (!hit)
          {
            // Why missed: the prediction overlapping it most, and how big that is against it.
            double best = 0.0;
            std::uint16_t best_id = 0;
            for (const sp::Detection2D& d : masks.detections)
              if (table.iou(d.id, gt.instance_id) > best) best = table.iou(d.id, gt.instance_id), best_id = d.id;
            const auto pp = table.predicted_pixels.find(best_id);
            std::printf("miss %s px %d cut %d range %.1f: best IoU %.2f, its size %.2f of the truth\n",
                        gt.class_name.c_str(), gt.visible_pixels, gt.cut_by_border, gt.T_cam_box.translation().norm(),
                        best, pp == table.predicted_pixels.end() ? 0.0 : double(pp->second) / gt.visible_pixels);
          }
        }
        for (const auto& entry : truth_of)
        {
          if (entry.second != gt.instance_id) continue;
          ++t.found;
          t.iou.push_back(table.iou(entry.first, entry.second));
          for (const sp::Detection2D& d : masks.detections)
            if (d.id == entry.first)
            {
              ++t.class_known;
              if (d.class_name == gt.class_name) ++t.class_right;
              // Scored as told only where what is visible of it fits no other class (class_visibility.h).
              const std::vector<std::string> others = otherClassesThatFit(
                  visibleExtent(points.data(), 4, labels.data(), n, gt.instance_id, gt.T_cam_box, gt.dimensions),
                  gt.dimensions, full_catalog.classes(), gt.class_name, 0.10);
              if (others.empty())
              {
                ++t.told;
                if (d.class_name == gt.class_name) ++t.told_right;
              }
              if (verbose)
              {
                std::string fits;
                for (const std::string& o : others) fits += " " + o;
                std::printf("class %s -> %s (%.2f) pred %u px %d cut %d range %.1f%s%s\n", gt.class_name.c_str(),
                            d.class_name.c_str(), d.score, d.id, gt.visible_pixels, gt.cut_by_border,
                            gt.T_cam_box.translation().norm(), others.empty() ? "" : "; the view fits", fits.c_str());
              }
            }
        }
      }
      if (!chain) continue;
      // The chain through the ground-truth masks, then through the depth masks relabelled with the ids of the
      // enclosures they matched (the rest get ids no enclosure has).
      const std::vector<sp::Detection2D> truth_detections = sp::makeSegmentation(
          labels.data(), camera.width, camera.height, truth, sp::SegmentationDegradation(), scene.catalog, 0, 0);
      const sp::CuboidPipelineConfig config;
      for (const ViewResult& r :
           scoreFit(sp::fitCuboids(cloud, sp::LabelView::mono16(labels.data(), camera.width, camera.height),
                                   truth_detections, scene.catalog, config),
                    truth, 2000))
        if (r.range <= 4.0) rows.truth.add(r);
      std::map<std::uint16_t, std::uint16_t> relabel;
      std::uint16_t spare = 60000;
      for (sp::Detection2D& d : masks.detections)
      {
        const auto it = truth_of.find(d.id);
        relabel[d.id] = it != truth_of.end() ? it->second : spare++;
        d.id = relabel[d.id];
      }
      for (std::uint16_t& l : masks.labels)
        if (l) l = relabel[l];
      for (const ViewResult& r :
           scoreFit(sp::fitCuboids(cloud, sp::LabelView::mono16(masks.labels.data(), camera.width, camera.height),
                                   masks.detections, scene.catalog, config),
                    truth, 2000))
        if (r.range <= 4.0) rows.depth.add(r);
    }
    printTally(name, t);
    chain_rows.push_back(rows);
    if (enclosure_ids.empty())  // no enclosure: every prediction here is a box-like piece of equipment
    {
      std::printf("%-16s %d predictions (%d with a catalog class) on box-shaped equipment of catalog-like sizes\n", "",
                  t.predicted, t.predicted_catalog);
      continue;
    }
    all.frames += t.frames;
    all.eligible += t.eligible;
    all.found += t.found;
    all.predicted += t.predicted;
    all.predicted_catalog += t.predicted_catalog;
    all.true_positive += t.true_positive;
    all.true_positive_catalog += t.true_positive_catalog;
    all.class_right += t.class_right;
    all.class_known += t.class_known;
    all.told += t.told;
    all.told_right += t.told_right;
    all.iou.insert(all.iou.end(), t.iou.begin(), t.iou.end());
    all.ms.insert(all.ms.end(), t.ms.begin(), t.ms.end());
  }
  printTally("with enclosures", all);
  std::printf(
      "prec_cat: predictions with a catalog class that match an enclosure; prec_all: with `unknown` ones; "
      "class%%: right class among the enclosures found; told%%: among those whose visible extents fit no other class "
      "within 10 %% (told: how many); ms: this machine, not a benchmark\n");

  if (chain)
  {
    std::printf(
        "\nThe cuboid chain on the same frames, enclosures with >= 2000 px within 4 m, through ground-truth "
        "masks and through the DepthSegmenter's (success: right face, 2 %% of range, 2 deg)\n");
    std::printf("%-16s %-7s %6s %7s %7s %8s | %8s %8s | %7s %7s\n", "scene", "masks", "boxes", "fitted", "face%",
                "success%", "t_med mm", "t_p90 mm", "r_med", "r_p90");
    for (const ChainRows& r : chain_rows)
    {
      chainRow(r.name.c_str(), "truth", r.truth);
      chainRow(r.name.c_str(), "depth", r.depth);
    }
  }

  if (real)
  {
    const std::string root = std::string(SP_SHARED_DIR) + "/data/boxes";
    std::printf(
        "\nReal scenes (%s): IoU of each labelled instance with its best DepthSegmenter mask (mOSD labels "
        "are annotations; pcltest masks were made geometrically)\n",
        root.c_str());
    const char* names[] = {"6dof_cheezit",
                           "6dof_sugar",
                           "mosd_learn00",
                           "mosd_learn05",
                           "mosd_learn13",
                           "mosd_learn17",
                           "mosd_learn21",
                           "mosd_learn23",
                           "pcltest_grabber_142255_814",
                           "pcltest_grabber_142256_068",
                           "pcltest_grabber_142256_332",
                           "pcltest_milk_carton"};
    sp::Catalog catalog;
    try
    {
      catalog = sp::Catalog::load(root + "/catalog.yaml");
    }
    catch (const std::exception& e)
    {
      std::printf("skipped: %s (../shared is absent in a user's clone)\n", e.what());
      return 0;
    }
    sp::DepthSegmenter segmenter(seg_config, catalog);
    std::vector<double> ious;
    for (const char* name : names)
    {
      sp::SceneFolder folder;
      try
      {
        folder = sp::readSceneFolder(root + "/" + name);
      }
      catch (const std::exception& e)
      {
        std::printf("%-28s %s\n", name, e.what());
        continue;
      }
      const sp::InstanceMasks masks = segmenter.segment(
          folder.cloud(), nullptr, Eigen::Vector3d::Zero(),
          use_colour ? sp::CloudColour::packedRgb(folder.points.data(), folder.width) : sp::CloudColour());
      const OverlapTable table(masks.labels.data(), folder.labels.data(), folder.width * folder.height);
      std::printf("%-28s %2zu masks:", name, masks.detections.size());
      for (const sp::Detection2D& inst : folder.instances)
      {
        double best = 0.0;
        for (const sp::Detection2D& d : masks.detections) best = std::max(best, table.iou(d.id, inst.id));
        ious.push_back(best);
        std::printf("  id %u %.2f", inst.id, best);
      }
      std::printf("\n");
    }
    std::printf("%-28s median IoU %.2f over %zu instances\n", "real scenes", median(ious), ious.size());
  }
  return 0;
}
