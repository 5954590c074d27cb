// The only core translation unit with PCL (pcl::io for the PCD files); no PCL type leaves it.
#include "substation_perception/io/scene_folder.h"

#include "substation_perception/common/config_error.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

namespace substation_perception
{
namespace core
{
CloudView SceneFolder::cloud() const
{
  if (!depth_mm.empty())
    return CloudView::depthImage(depth_mm.data(), width, height, 2 * width, CloudView::Encoding::depth_u16,
                                 static_cast<float>(camera.fx), static_cast<float>(camera.fy),
                                 static_cast<float>(camera.cx), static_cast<float>(camera.cy));
  return CloudView::packedXyz(points.data(), width, height);
}

LabelView SceneFolder::labelView() const
{
  return LabelView::mono16(labels.data(), width, height);
}

const GroundTruthBox* SceneFolder::truth(std::uint16_t id) const
{
  for (const GroundTruthBox& g : ground_truth)
    if (g.instance_id == id) return &g;
  return nullptr;
}

namespace
{
std::string join(const std::string& dir, const std::string& file)
{
  return dir.empty() || dir.back() == '/' ? dir + file : dir + "/" + file;
}

std::string baseName(std::string dir)
{
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  const std::size_t slash = dir.find_last_of('/');
  return slash == std::string::npos ? dir : dir.substr(slash + 1);
}

/// A header word as the user can read it: at most 24 bytes, those outside printable ASCII as \xNN (a NUL cut the
/// message there).
std::string printable(const std::string& word)
{
  std::string out;
  for (std::size_t k = 0; k < word.size() && k < 24; ++k)
  {
    const unsigned char c = static_cast<unsigned char>(word[k]);
    if (c >= 0x20 && c < 0x7f)
    {
      out += static_cast<char>(c);
      continue;
    }
    static const char kHex[] = "0123456789abcdef";
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 15];
  }
  if (word.size() > 24) out += "...";
  return out;
}

bool fileExists(const std::string& path)
{
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

YAML::Node loadYaml(const std::string& path)
{
  if (!fileExists(path)) throw ConfigError(path, "missing");
  try
  {
    return YAML::LoadFile(path);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(path, std::string("malformed YAML: ") + e.what());
  }
}

template <typename T>
T get(const YAML::Node& node, const std::string& path, const std::string& field)
{
  if (!node) throw ConfigError(path, field + ": missing");
  try
  {
    return node.as<T>();
  }
  catch (const YAML::Exception&)
  {
    throw ConfigError(path, field + ": has the wrong type");
  }
}

std::vector<double> numbers(const YAML::Node& node, const std::string& path, const std::string& field, std::size_t n)
{
  if (!node || !node.IsSequence() || node.size() != n)
    throw ConfigError(path, field + ": must be a list of " + std::to_string(n) + " numbers");
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = get<double>(node[i], path, field + "[" + std::to_string(i) + "]");
  return out;
}

/// PCL's readHeader allocates POINTS (or WIDTH x HEIGHT) x the point's size before it reads a point: a header claiming
/// more points than the file holds allocated gigabytes (scripts/fuzz, fuzz_scene_folder: 2.3 GB from a 6 kB file). The
/// header's numbers are checked against the file first: at most 16 M points (4096 x 4096), and for ascii and binary
/// data the bytes they need at the least.
/// A scene folder's PNG, decoded by OpenCV only once it is known to be a PNG of a sane size: cv::imread picks its
/// decoder from the content, so a file named .png could reach any of OpenCV's readers (BMP, Sun raster, PxM, HDR,
/// ...), the less-fuzzed ones included; and a PNG's header alone makes OpenCV allocate what it claims.
cv::Mat readPng(const std::string& path, int flags)
{
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "cannot be read (missing, or no permission)");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 33 || bytes.compare(0, 8, kSignature, 8) != 0 || bytes.compare(12, 4, "IHDR") != 0)
    throw ConfigError(path, "not a PNG file (the scene folder's images are PNGs)");
  const auto be32 = [&](std::size_t at)
  {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at])) << 24 |
           static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 1])) << 16 |
           static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 2])) << 8 |
           static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 3]));
  };
  const std::uint64_t width = be32(16), height = be32(20);
  if (width == 0 || height == 0 || width * height > (16u << 20))
    throw ConfigError(path, "PNG of " + std::to_string(width) + "x" + std::to_string(height) +
                                " pixels: not a camera's image (at most 16 M pixels)");
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat image = cv::imdecode(buffer, flags);
  if (image.empty()) throw ConfigError(path, "cannot be decoded as a PNG");
  return image;
}

/// The PCD header as the format defines it, checked before PCL reads the file: PCL parses line by line and acts on
/// each (sizes, offsets, allocation), so a header with repeated, missing or misordered lines can leave its buffer and
/// its offsets inconsistent, in code ASan does not instrument (fuzz_scene_folder: a huge POINTS allocated gigabytes;
/// COUNT -1 spun for seconds).
void checkPcdHeader(const std::string& path)
{
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const double file_bytes = static_cast<double>(in.tellg());
  in.seekg(0);
  static const std::vector<std::string> kOrder = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                                  "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::size_t next = 0;  // the next keyword allowed in kOrder
  std::vector<std::string> fields, types;
  std::vector<double> sizes, counts;
  double width = 0.0, height = 0.0, points = 0.0;
  std::string line, data;
  for (int n = 0; n < 64 && data.empty() && std::getline(in, line); ++n)
  {
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    const auto at = std::find(kOrder.begin() + static_cast<long>(next), kOrder.end(), key);
    if (at == kOrder.end())
      throw ConfigError(path, "PCD header line '" + printable(key) +
                                  "' unknown, repeated or out of order (VERSION FIELDS SIZE "
                                  "TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS DATA, each once)");
    next = static_cast<std::size_t>(at - kOrder.begin()) + 1;
    std::string word;
    double v = 0.0;
    if (key == "FIELDS")
      while (ls >> word) fields.push_back(word);
    else if (key == "TYPE")
      while (ls >> word) types.push_back(word);
    else if (key == "SIZE")
      while (ls >> v) sizes.push_back(v);
    else if (key == "COUNT")
      while (ls >> v) counts.push_back(v);
    else if (key == "WIDTH")
      ls >> width;
    else if (key == "HEIGHT")
      ls >> height;
    else if (key == "POINTS")
      ls >> points;
    else if (key == "DATA")
      ls >> data;
  }
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw ConfigError(path, "not a PCD file (no DATA ascii / binary / binary_compressed line)");
  // PCL before 1.15 (Debian 12 has 1.13) reads header lines past DATA until one starts with no keyword: a SIZE or
  // COUNT there made its points wider after their buffer was sized, and the reader wrote past it (fuzz_scene_folder;
  // fixed upstream by PCL commit 231bf39). The lines PCL would still take as header are refused here.
  while (std::getline(in, line))
  {
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key.empty()) break;  // whitespace only: PCL stops here
    if (key[0] == '#' || key.compare(0, 7, "VERSION") == 0) continue;
    // PCL matches each keyword (and COLUMNS, its old name of FIELDS) as a prefix.
    for (const std::string& keyword : kOrder)
      if (key.compare(0, keyword.size(), keyword) == 0 || key.compare(0, 7, "COLUMNS") == 0)
        throw ConfigError(path,
                          "PCD header line '" + printable(key.substr(0, 9)) + "' after DATA: the header ends at DATA");
    break;  // the first point
  }
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()))
    throw ConfigError(path, "PCD header: FIELDS, SIZE, TYPE (and COUNT) must name the same number of fields");
  for (std::size_t k = 0; k < fields.size(); ++k)
  {
    const double v = sizes[k];
    if (!(v == 1.0 || v == 2.0 || v == 4.0 || v == 8.0)) throw ConfigError(path, "SIZE: each must be 1, 2, 4 or 8");
    if (types[k] != "I" && types[k] != "U" && (types[k] != "F" || v < 4.0))
      throw ConfigError(path, "TYPE: each must be I, U or F (F of SIZE 4 or 8)");
  }
  // PCL takes COUNT -1 as about 4 G values a field and spins over them (fuzz_scene_folder: 14 s for 124 bytes).
  for (const double v : counts)
    if (!(v >= 1.0 && v <= 65536.0)) throw ConfigError(path, "COUNT: each must be 1 to 65536");
  if (!(width >= 1.0 && height >= 1.0) || width != std::floor(width) || height != std::floor(height) ||
      points != width * height)
    throw ConfigError(path, "PCD header: WIDTH and HEIGHT must be positive and POINTS their product");
  if (!(points <= 4096.0 * 4096.0))
    throw ConfigError(path, "WIDTH x HEIGHT or POINTS is more than 16 M points: not a camera's cloud");
  double point_bytes = 0.0, values = 0.0;
  for (std::size_t k = 0; k < sizes.size(); ++k)
  {
    const double count = k < counts.size() ? counts[k] : 1.0;
    point_bytes += sizes[k] * count;
    values += count;
  }
  if ((data == "binary" && points * point_bytes > file_bytes) ||
      (data == "ascii" && points * values * 2.0 > file_bytes))
    throw ConfigError(path, "truncated: the header's WIDTH x HEIGHT points do not fit in the file");
}

void readCloud(const std::string& path, SceneFolder& scene)
{
  if (!fileExists(path)) throw ConfigError(path, "missing (and no depth.png either)");
  checkPcdHeader(path);
  // The header first: PCL 1.13's PCDReader::read crashes on a file whose header it could not parse.
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_index = 0;
  if (reader.readHeader(path, header, origin, orientation, version, data_type, data_index) < 0 ||
      header.fields.empty() || header.width == 0 || header.height == 0)
    throw ConfigError(path, "not a PCD file (no FIELDS / WIDTH / HEIGHT / POINTS header)");
  pcl::PCLPointCloud2 cloud;
  if (reader.read(path, cloud) < 0) throw ConfigError(path, "cannot be read as a PCD file");
  if (cloud.height <= 1) throw ConfigError(path, "cloud is not organized (HEIGHT must be > 1)");
  int offset[4] = {-1, -1, -1, -1};
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (const pcl::PCLPointField& f : cloud.fields)
  {
    for (int k = 0; k < 4; ++k)
    {
      const bool name_ok = f.name == names[k] || (k == 3 && f.name == "rgba");
      if (!name_ok) continue;
      if (k < 3 && (f.datatype != pcl::PCLPointField::FLOAT32 || f.count != 1))
        throw ConfigError(path, std::string("field ") + names[k] + " must be one float32");
      offset[k] = static_cast<int>(f.offset);
    }
  }
  for (int k = 0; k < 3; ++k)
    if (offset[k] < 0) throw ConfigError(path, std::string("has no field ") + names[k]);
  // PCL takes the header's offsets and steps as they are: a field past its point, or points past their row, read
  // outside the data (scripts/fuzz, fuzz_scene_folder).
  for (int k = 0; k < 4; ++k)
    if (offset[k] >= 0 && static_cast<std::size_t>(offset[k]) + sizeof(float) > cloud.point_step)
      throw ConfigError(path, std::string("field ") + names[k] + " lies outside its point (POINT_STEP / SIZE)");
  if (static_cast<std::uint64_t>(cloud.point_step) * cloud.width > cloud.row_step)
    throw ConfigError(path, "points overrun their row (WIDTH x point size > row)");
  scene.has_colour = offset[3] >= 0;
  scene.width = static_cast<int>(cloud.width);
  scene.height = static_cast<int>(cloud.height);
  const std::size_t n = static_cast<std::size_t>(scene.width) * scene.height;
  if (cloud.data.size() < static_cast<std::size_t>(cloud.row_step) * cloud.height)
    throw ConfigError(path, "truncated point data");
  scene.points.assign(4 * n, 0.0f);
  for (int v = 0; v < scene.height; ++v)
  {
    for (int u = 0; u < scene.width; ++u)
    {
      const std::uint8_t* p = cloud.data.data() + static_cast<std::size_t>(v) * cloud.row_step +
                              static_cast<std::size_t>(u) * cloud.point_step;
      float* out = &scene.points[4 * (static_cast<std::size_t>(v) * scene.width + u)];
      for (int k = 0; k < 4; ++k)
        if (offset[k] >= 0) std::memcpy(out + k, p + offset[k], sizeof(float));
    }
  }
}

void readDepthPng(const std::string& path, SceneFolder& scene)
{
  const cv::Mat image = readPng(path, cv::IMREAD_UNCHANGED);
  if (image.channels() != 1 || image.depth() != CV_16U)
    throw ConfigError(path, "must be a single-channel 16-bit PNG of millimetres");
  if (image.rows <= 1) throw ConfigError(path, "is not organized (one row)");
  scene.width = image.cols;
  scene.height = image.rows;
  scene.depth_mm.resize(static_cast<std::size_t>(scene.width) * scene.height);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      scene.depth_mm[static_cast<std::size_t>(v) * scene.width + u] = image.at<std::uint16_t>(v, u);
}

/// depth.png's points (with camera_info's K) into points, and color.png's rgb when the folder has one.
void depthToPoints(const std::string& directory, SceneFolder& scene)
{
  const std::size_t n = static_cast<std::size_t>(scene.width) * scene.height;
  scene.points.assign(4 * n, 0.0f);
  const CloudView view = scene.cloud();
  for (std::size_t i = 0; i < n; ++i)
  {
    const Eigen::Vector3f p = view.point(static_cast<int>(i));
    std::memcpy(&scene.points[4 * i], p.data(), 3 * sizeof(float));
  }
  const std::string color = join(directory, "color.png");
  if (!fileExists(color)) return;
  // Decoded as stored and converted here, so that less of the work runs in OpenCV's uninstrumented code (the open
  // fuzz_scene_folder finding, doc/reliability.md).
  const cv::Mat image = readPng(color, cv::IMREAD_UNCHANGED);
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    throw ConfigError(color, "must be an 8-bit grey, RGB or RGBA PNG");
  if (image.cols != scene.width || image.rows != scene.height)
  {
    std::ostringstream s;
    s << "is " << image.cols << "x" << image.rows << " but depth.png is " << scene.width << "x" << scene.height;
    throw ConfigError(color, s.str());
  }
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
    {
      const std::uint8_t* px = image.ptr<std::uint8_t>(v) + static_cast<std::size_t>(u) * image.channels();
      const std::uint8_t grey = px[0];
      const cv::Vec3b bgr = image.channels() == 1 ? cv::Vec3b(grey, grey, grey) : cv::Vec3b(px[0], px[1], px[2]);
      const std::uint32_t rgb = (static_cast<std::uint32_t>(bgr[2]) << 16) | (static_cast<std::uint32_t>(bgr[1]) << 8) |
                                static_cast<std::uint32_t>(bgr[0]);
      std::memcpy(&scene.points[4 * (static_cast<std::size_t>(v) * scene.width + u) + 3], &rgb, sizeof(rgb));
    }
  scene.has_colour = true;
}

void readLabels(const std::string& path, SceneFolder& scene)
{
  if (!fileExists(path)) throw ConfigError(path, "missing");
  const cv::Mat image = readPng(path, cv::IMREAD_UNCHANGED);
  if (image.channels() != 1) throw ConfigError(path, "must be a single-channel image");
  if (image.depth() != CV_8U && image.depth() != CV_16U) throw ConfigError(path, "must be 8- or 16-bit");
  if (image.cols != scene.width || image.rows != scene.height)
  {
    std::ostringstream s;
    s << "is " << image.cols << "x" << image.rows << " but cloud.pcd is " << scene.width << "x" << scene.height;
    throw ConfigError(path, s.str());
  }
  scene.labels.resize(static_cast<std::size_t>(scene.width) * scene.height);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      scene.labels[static_cast<std::size_t>(v) * scene.width + u] =
          image.depth() == CV_8U ? image.at<std::uint8_t>(v, u) : image.at<std::uint16_t>(v, u);
}

void readInstances(const std::string& path, SceneFolder& scene)
{
  const YAML::Node root = loadYaml(path);
  if (!root || root.IsNull()) return;  // a frame without detections
  if (!root.IsSequence()) throw ConfigError(path, "must be a list of {id, class, score}");
  for (std::size_t i = 0; i < root.size(); ++i)
  {
    const std::string field = "[" + std::to_string(i) + "]";
    const int id = get<int>(root[i]["id"], path, field + ".id");
    if (id <= 0 || id > 65535) throw ConfigError(path, field + ".id: must be in [1, 65535]");
    Detection2D d;
    d.id = static_cast<std::uint16_t>(id);
    d.class_name = get<std::string>(root[i]["class"], path, field + ".class");
    d.score = root[i]["score"] ? get<float>(root[i]["score"], path, field + ".score") : 1.0f;
    scene.instances.push_back(d);
  }
}

void readCameraInfo(const std::string& path, SceneFolder& scene)
{
  const YAML::Node root = loadYaml(path);
  CameraIntrinsics c;
  c.width = get<int>(root["width"], path, "width");
  c.height = get<int>(root["height"], path, "height");
  const std::vector<double> k = numbers(root["K"], path, "K", 9);
  c.fx = k[0];
  c.cx = k[2];
  c.fy = k[4];
  c.cy = k[5];
  const std::string problem = c.validate();
  if (!problem.empty()) throw ConfigError(path, problem);
  if (c.width != scene.width || c.height != scene.height)
  {
    std::ostringstream s;
    s << "is for " << c.width << "x" << c.height << " but cloud.pcd is " << scene.width << "x" << scene.height;
    throw ConfigError(path, s.str());
  }
  scene.camera = c;
}

void readGroundTruth(const std::string& path, SceneFolder& scene)
{
  const YAML::Node root = loadYaml(path);
  const YAML::Node instances = root["instances"];
  if (!instances || !instances.IsMap())
    throw ConfigError(path, "instances: must be a map id -> {class, T_cam_box, dims}");
  for (const auto& entry : instances)
  {
    const std::string field = "instances." + entry.first.as<std::string>();
    GroundTruthBox g;
    const int id = get<int>(entry.first, path, field);
    if (id <= 0 || id > 65535) throw ConfigError(path, field + ": id must be in [1, 65535]");
    g.instance_id = static_cast<std::uint16_t>(id);
    g.class_name = get<std::string>(entry.second["class"], path, field + ".class");
    const std::vector<double> t = numbers(entry.second["T_cam_box"], path, field + ".T_cam_box", 16);
    const std::vector<double> d = numbers(entry.second["dims"], path, field + ".dims", 3);
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = t[i];
    g.T_cam_box.matrix() = m;
    g.T_map_box = g.T_cam_box;
    g.dimensions = Eigen::Vector3d(d[0], d[1], d[2]);
    scene.ground_truth.push_back(g);
  }
}

void makeDirectory(const std::string& dir)
{
  std::string partial;
  std::stringstream ss(dir);
  std::string piece;
  if (!dir.empty() && dir[0] == '/') partial = "/";
  while (std::getline(ss, piece, '/'))
  {
    if (piece.empty()) continue;
    partial += piece + "/";
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST)
      throw ConfigError(dir, std::string("cannot create directory: ") + std::strerror(errno));
  }
}

std::ofstream openOut(const std::string& path)
{
  std::ofstream out(path);
  if (!out) throw ConfigError(path, "cannot be written");
  out << std::setprecision(9);
  return out;
}
}  // namespace

SceneFolder readSceneFolder(const std::string& directory)
{
  SceneFolder scene;
  scene.path = directory;
  scene.name = baseName(directory);
  const std::string pcd = join(directory, "cloud.pcd"), depth = join(directory, "depth.png");
  const bool from_depth = !fileExists(pcd) && fileExists(depth);
  if (from_depth)
    readDepthPng(depth, scene);
  else
    readCloud(pcd, scene);
  readLabels(join(directory, "labels.png"), scene);
  readInstances(join(directory, "instances.yaml"), scene);
  readCameraInfo(join(directory, "camera_info.yaml"), scene);
  if (from_depth) depthToPoints(directory, scene);
  const std::string gt = join(directory, "gt.yaml");
  if (fileExists(gt)) readGroundTruth(gt, scene);
  return scene;
}

void writeSceneFolder(const std::string& directory, const SceneFolder& scene, const std::string& note)
{
  const std::size_t n = static_cast<std::size_t>(scene.width) * scene.height;
  if (scene.width <= 0 || scene.height <= 1 || scene.points.size() != 4 * n || scene.labels.size() != n)
    throw ConfigError(directory, "scene buffers do not match width x height");
  makeDirectory(directory);

  pcl::PCLPointCloud2 cloud;
  cloud.width = static_cast<std::uint32_t>(scene.width);
  cloud.height = static_cast<std::uint32_t>(scene.height);
  cloud.point_step = 16;
  cloud.row_step = 16 * cloud.width;
  cloud.is_dense = false;
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int k = 0; k < 4; ++k)
  {
    pcl::PCLPointField f;
    f.name = names[k];
    f.offset = static_cast<std::uint32_t>(4 * k);
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    cloud.fields.push_back(f);
  }
  cloud.data.resize(4 * n * sizeof(float));
  std::memcpy(cloud.data.data(), scene.points.data(), cloud.data.size());
  const std::string pcd = join(directory, "cloud.pcd");
  if (pcl::io::savePCDFile(pcd, cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), true) < 0)
    throw ConfigError(pcd, "cannot be written");

  const std::string png = join(directory, "labels.png");
  const cv::Mat labels(scene.height, scene.width, CV_16UC1, const_cast<std::uint16_t*>(scene.labels.data()));
  if (!cv::imwrite(png, labels)) throw ConfigError(png, "cannot be written");

  std::ofstream inst = openOut(join(directory, "instances.yaml"));
  if (!note.empty()) inst << "# " << note << "\n";
  if (scene.instances.empty()) inst << "[]\n";
  for (const Detection2D& d : scene.instances)
    inst << "- id: " << d.id << "\n  class: " << d.class_name << "\n  score: " << d.score << "\n";

  const CameraIntrinsics& c = scene.camera;
  std::ofstream info = openOut(join(directory, "camera_info.yaml"));
  info << "header:\n  frame_id: camera_optical_frame\nwidth: " << scene.width << "\nheight: " << scene.height
       << "\ndistortion_model: plumb_bob\nD: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
       << "K: [" << c.fx << ", 0.0, " << c.cx << ", 0.0, " << c.fy << ", " << c.cy << ", 0.0, 0.0, 1.0]\n"
       << "R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
       << "P: [" << c.fx << ", 0.0, " << c.cx << ", 0.0, 0.0, " << c.fy << ", " << c.cy
       << ", 0.0, 0.0, 0.0, 1.0, 0.0]\n"
       << "binning_x: 0\nbinning_y: 0\nroi:\n  x_offset: 0\n  y_offset: 0\n  height: 0\n  width: 0\n"
       << "  do_rectify: false\n";

  if (scene.ground_truth.empty()) return;
  std::ofstream gt = openOut(join(directory, "gt.yaml"));
  gt << "# T_cam_box: 4x4 row-major (16 numbers), box frame -> camera optical frame, metres;\n"
     << "# box origin = box centre, axes along the edges; dims [x,y,z] in metres along those axes.\ninstances:\n";
  for (const GroundTruthBox& g : scene.ground_truth)
  {
    const Eigen::Matrix4d m = g.T_cam_box.matrix();
    gt << "  " << g.instance_id << ":\n    class: " << g.class_name << "\n    T_cam_box: [";
    for (int i = 0; i < 16; ++i) gt << (i ? ", " : "") << m(i / 4, i % 4);
    gt << "]\n    dims: [" << g.dimensions.x() << ", " << g.dimensions.y() << ", " << g.dimensions.z() << "]\n";
  }
}

}  // namespace core
}  // namespace substation_perception
