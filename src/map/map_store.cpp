// Map persistence: atomic file writes, the generation scheme of the .bt files, the registry YAML.
#include "substation_perception/map/map_store.h"

#include "substation_perception/common/config_error.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace substation_perception
{
namespace core
{
namespace
{
const char* const kFormat = "substation_perception/enclosure_map";
const int kFormatVersion = 1;

std::uint64_t fnv1a64(const std::string& bytes)
{
  std::uint64_t h = 1469598103934665603ULL;
  for (const char c : bytes)
  {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

std::string hex(std::uint64_t v)
{
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << v;
  return s.str();
}

std::string ioError(const std::string& what, const std::string& path)
{
  return what + " " + path + ": " + std::strerror(errno);
}

void makeDirectories(const std::string& directory)
{
  std::string partial;
  std::istringstream parts(directory);
  std::string part;
  if (!directory.empty() && directory[0] == '/') partial = "/";
  while (std::getline(parts, part, '/'))
  {
    if (part.empty()) continue;
    partial += part + "/";
    if (::mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST)
      throw ConfigError("map_directory", ioError("cannot create", partial));
  }
}

std::string readFile(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path, "cannot read");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string join(const std::string& directory, const std::string& file)
{
  return directory.empty() || directory.back() == '/' ? directory + file : directory + "/" + file;
}

void syncDirectory(const std::string& path)
{
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;  // best effort: the rename is already atomic
  ::fsync(fd);
  ::close(fd);
}

void emitVector(YAML::Emitter& out, const Eigen::Vector3d& v)
{
  out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

Eigen::Vector3d readVector(const YAML::Node& n, const std::string& field)
{
  if (!n || !n.IsSequence() || n.size() != 3) throw ConfigError(field, "must be a list of 3 numbers");
  Eigen::Vector3d v(n[0].as<double>(), n[1].as<double>(), n[2].as<double>());
  if (!v.allFinite()) throw ConfigError(field, "must be finite");
  return v;
}

/// Generation of the .bt a YAML names, 0 when none can be read.
long currentGeneration(const std::string& yaml_path)
{
  try
  {
    const YAML::Node root = YAML::LoadFile(yaml_path);
    if (root["generation"]) return root["generation"].as<long>();
  }
  catch (const std::exception&)
  {
  }
  return 0;
}

/// Removes N.<g>.bt for g != keep and stale N*.tmp files of an interrupted save.
void removeStale(const std::string& directory, const std::string& name, const std::string& keep)
{
  DIR* d = ::opendir(directory.c_str());
  if (d == nullptr) return;
  const std::string prefix = name + ".";
  while (const dirent* e = ::readdir(d))
  {
    const std::string f = e->d_name;
    if (f.compare(0, prefix.size(), prefix) != 0 || f == keep) continue;
    const std::string rest = f.substr(prefix.size());
    const bool bt = rest.size() > 3 && rest.compare(rest.size() - 3, 3, ".bt") == 0 &&
                    rest.find_first_not_of("0123456789") == rest.size() - 3;
    const bool tmp = rest.size() > 4 && rest.compare(rest.size() - 4, 4, ".tmp") == 0;
    if (bt || tmp) ::unlink(join(directory, f).c_str());
  }
  ::closedir(d);
}
}  // namespace

std::string checkMapName(const std::string& name)
{
  if (name.empty()) return "map name is empty";
  if (name.find('/') != std::string::npos) return "map name '" + name + "' contains '/': a file name only";
  if (name.find("..") != std::string::npos) return "map name '" + name + "' contains '..': a file name only";
  if (name[0] == '.') return "map name '" + name + "' starts with '.'";
  for (const char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      return "map name '" + name + "' has a character other than letters, digits, '_', '-', '.'";
  if (name.size() > 100) return "map name is longer than 100 characters";
  return std::string();
}

void writeFileAtomic(const std::string& path, const std::string& bytes, const std::function<void()>& before_rename)
{
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw ConfigError("map", ioError("cannot create", tmp));
  std::size_t done = 0;
  while (done < bytes.size())
  {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0)
    {
      if (errno == EINTR) continue;
      const std::string problem = ioError("cannot write", tmp);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw ConfigError("map", problem);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
  {
    const std::string problem = ioError("cannot sync", tmp);
    ::unlink(tmp.c_str());
    throw ConfigError("map", problem);
  }
  if (before_rename)
  {
    try
    {
      before_rename();
    }
    catch (...)
    {
      ::unlink(tmp.c_str());
      throw;
    }
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0)
  {
    const std::string problem = ioError("cannot rename to", path);
    ::unlink(tmp.c_str());
    throw ConfigError("map", problem);
  }
  syncDirectory(path);
}

bool mapExists(const std::string& directory, const std::string& name)
{
  struct stat st;
  return ::stat(join(directory, name + ".yaml").c_str(), &st) == 0;
}

namespace
{
void writeRegistry(const std::string& yaml_path, const OccupancyMap& map, const EnclosureRegistry& registry,
                   const std::string& map_frame, long generation, const std::string& bt_file, const std::string& tree,
                   const std::function<void()>& before_rename)
{
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << kFormatVersion;
  out << YAML::Key << "map_frame" << YAML::Value << map_frame;
  out << YAML::Key << "resolution" << YAML::Value << map.resolution();
  out << YAML::Key << "generation" << YAML::Value << generation;
  out << YAML::Key << "octree_file" << YAML::Value << bt_file;
  out << YAML::Key << "octree_bytes" << YAML::Value << tree.size();
  out << YAML::Key << "octree_fnv1a64" << YAML::Value << hex(fnv1a64(tree));
  out << YAML::Key << "next_id" << YAML::Value << registry.nextId();
  out << YAML::Key << "enclosures" << YAML::Value << YAML::BeginSeq;
  for (const Enclosure& e : registry.enclosures())
  {
    const Eigen::Quaterniond q(e.rotation);
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << e.id;
    out << YAML::Key << "class" << YAML::Value << e.class_name;
    out << YAML::Key << "dimensions" << YAML::Value;
    emitVector(out, e.dimensions);
    out << YAML::Key << "position" << YAML::Value;
    emitVector(out, e.position);
    out << YAML::Key << "orientation_xyzw" << YAML::Value << YAML::Flow << YAML::BeginSeq << q.x() << q.y() << q.z()
        << q.w() << YAML::EndSeq;
    out << YAML::Key << "covariance" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const double c : e.covariance) out << c;
    out << YAML::EndSeq;
    out << YAML::Key << "times_seen" << YAML::Value << e.times_seen;
    out << YAML::Key << "first_seen" << YAML::Value << e.first_seen;
    out << YAML::Key << "last_seen" << YAML::Value << e.last_seen;
    out << YAML::Key << "confirmed" << YAML::Value << e.confirmed;
    out << YAML::Key << "face_counts" << YAML::Value << YAML::Flow << YAML::BeginMap;
    for (int i = 0; i < 6; ++i) out << YAML::Key << kFaceNames[i] << YAML::Value << e.face_counts[i];
    out << YAML::EndMap;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  writeFileAtomic(yaml_path, std::string(out.c_str()) + "\n", before_rename);
}
}  // namespace

SavedMapInfo saveMap(const std::string& directory, const std::string& name, const OccupancyMap& map,
                     const EnclosureRegistry& registry, const std::string& map_frame,
                     const std::function<void()>& before_rename)
{
  const std::string problem = checkMapName(name);
  if (!problem.empty()) throw ConfigError("name", problem);
  if (directory.empty()) throw ConfigError("map_directory", "not set");
  makeDirectories(directory);
  SavedMapInfo info;
  info.yaml_path = join(directory, name + ".yaml");
  const long generation = currentGeneration(info.yaml_path) + 1;
  const std::string bt_file = name + "." + std::to_string(generation) + ".bt";
  info.octree_path = join(directory, bt_file);

  // 1. The new tree under a new name: the committed YAML still names the previous, complete one.
  const std::string tree = map.toBinary();
  writeFileAtomic(info.octree_path, tree);
  info.octree_bytes = tree.size();

  // 2. The YAML: the commit point. If it fails (a full disk), the new tree is removed: uncommitted, it would only
  // take the space the next attempt needs.
  try
  {
    writeRegistry(info.yaml_path, map, registry, map_frame, generation, bt_file, tree, before_rename);
  }
  catch (...)
  {
    ::unlink(info.octree_path.c_str());
    throw;
  }
  info.enclosures = registry.enclosures().size();

  // 3. Older generations and leftovers of an interrupted save.
  removeStale(directory, name, bt_file);
  return info;
}

void loadMap(const std::string& directory, const std::string& name, OccupancyMap* map, EnclosureRegistry* registry)
{
  const std::string problem = checkMapName(name);
  if (!problem.empty()) throw ConfigError("name", problem);
  const std::string yaml_path = join(directory, name + ".yaml");
  YAML::Node root;
  try
  {
    root = YAML::Load(readFile(yaml_path));
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(yaml_path, std::string("corrupt YAML: ") + e.what());
  }
  std::vector<Enclosure, Eigen::aligned_allocator<Enclosure>> enclosures;
  std::uint32_t next_id = 1;
  std::string bt_file;
  std::string field = "format";
  try
  {
    if (!root.IsMap() || !root["format"] || root["format"].as<std::string>() != kFormat)
      throw ConfigError(yaml_path, "not an enclosure map (format is not " + std::string(kFormat) + ")");
    field = "version";
    if (root["version"].as<int>() != kFormatVersion) throw ConfigError(yaml_path, "unsupported version");
    field = "resolution";
    const double res = root["resolution"].as<double>();
    if (std::abs(res - map->resolution()) > 1e-9)
    {
      std::ostringstream m;
      m << "resolution " << res << " m differs from the configured " << map->resolution() << " m";
      throw ConfigError(yaml_path, m.str());
    }
    field = "octree_file";
    bt_file = root["octree_file"].as<std::string>();
    if (!checkMapName(bt_file).empty()) throw ConfigError(yaml_path, "octree_file must be a file name");
    field = "next_id";
    next_id = root["next_id"].as<std::uint32_t>();
    field = "enclosures";
    const YAML::Node list = root["enclosures"];
    if (!list || !list.IsSequence()) throw ConfigError(yaml_path, "enclosures: must be a list");
    for (std::size_t i = 0; i < list.size(); ++i)
    {
      const YAML::Node n = list[i];
      const std::string f = "enclosures[" + std::to_string(i) + "]";
      field = f;
      Enclosure e;
      e.id = n["id"].as<std::uint32_t>();
      e.class_name = n["class"].as<std::string>();
      e.dimensions = readVector(n["dimensions"], yaml_path + ": " + f + ".dimensions");
      if (e.dimensions.minCoeff() <= 0.0) throw ConfigError(yaml_path, f + ".dimensions: must be > 0");
      e.position = readVector(n["position"], yaml_path + ": " + f + ".position");
      const YAML::Node q = n["orientation_xyzw"];
      if (!q || !q.IsSequence() || q.size() != 4) throw ConfigError(yaml_path, f + ".orientation_xyzw: 4 numbers");
      Eigen::Quaterniond quat(q[3].as<double>(), q[0].as<double>(), q[1].as<double>(), q[2].as<double>());
      if (!quat.coeffs().allFinite() || quat.norm() < 0.5)
        throw ConfigError(yaml_path, f + ".orientation_xyzw: not a rotation");
      e.rotation = quat.normalized().toRotationMatrix();
      const YAML::Node c = n["covariance"];
      if (!c || !c.IsSequence() || c.size() != 36) throw ConfigError(yaml_path, f + ".covariance: 36 numbers");
      for (int k = 0; k < 36; ++k) e.covariance[k] = c[k].as<double>();
      e.times_seen = n["times_seen"].as<int>();
      e.first_seen = n["first_seen"].as<double>();
      e.last_seen = n["last_seen"].as<double>();
      e.confirmed = n["confirmed"].as<bool>();
      const YAML::Node faces = n["face_counts"];
      if (faces)
        for (int k = 0; k < 6; ++k)
          if (faces[kFaceNames[k]]) e.face_counts[k] = faces[kFaceNames[k]].as<int>();
      enclosures.push_back(e);
    }
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(yaml_path, field + ": missing or wrong type (" + e.what() + ")");
  }

  const std::string bt_path = join(directory, bt_file);
  const std::string tree = readFile(bt_path);
  try
  {
    if (tree.size() != root["octree_bytes"].as<std::size_t>() ||
        hex(fnv1a64(tree)) != root["octree_fnv1a64"].as<std::string>())
      throw ConfigError(bt_path, "corrupt: size or hash differs from " + yaml_path);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(yaml_path, std::string("octree_bytes / octree_fnv1a64: ") + e.what());
  }
  OccupancyMap loaded = OccupancyMap::fromBinary(tree, map->config());
  // Everything read and checked: only now the current map is replaced.
  *map = std::move(loaded);
  registry->assign(enclosures, next_id);
}

}  // namespace core
}  // namespace substation_perception
