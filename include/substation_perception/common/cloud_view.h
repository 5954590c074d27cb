/// \file
/// \brief Zero-copy read access to an organized point cloud buffer, a depth image, and a label image buffer.
///
/// The core never owns or copies a frame: a CloudView points into the bytes of a sensor_msgs/PointCloud2 (or any
/// buffer with the same layout), or of a depth image (16UC1 millimetres or 32FC1 metres) with its pinhole
/// intrinsics, and reads points in place: from a depth image each point is made on the fly from (u, v, depth).
/// Organized index = v * width + u.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief The depth (m) a depth image's pixel bytes hold, NaN where invalid: 0 in 16-bit (times `scale`); NaN, inf
/// or <= 0 in float. The one rule for every reader of depth images.
inline float decodeDepth(const std::uint8_t* p, bool sixteen_bit, float scale)
{
  if (sixteen_bit)
  {
    std::uint16_t d;
    std::memcpy(&d, p, sizeof(d));
    return d != 0 ? static_cast<float>(d) * scale : std::numeric_limits<float>::quiet_NaN();
  }
  float z;
  std::memcpy(&z, p, sizeof(z));
  return z > 0.0f && z < std::numeric_limits<float>::infinity() ? z : std::numeric_limits<float>::quiet_NaN();
}

/// \brief A depth (m) as a 16UC1 pixel (mm), 0 where it is invalid or beyond what 16 bits hold: decodeDepth's inverse.
inline std::uint16_t toMillimetres(float z)
{
  return z > 0.0f && z < 65.535f ? static_cast<std::uint16_t>(std::lround(z * 1000.0f)) : 0;
}

/// \brief Read-only view of an organized cloud of float32 x, y, z fields, or of a depth image and its intrinsics
/// (camera optical frame, metres either way).
struct CloudView
{
  /// What the bytes are. A depth image's invalid pixels (0 in 16UC1; NaN, inf or <= 0 in 32FC1) read as NaN.
  enum class Encoding
  {
    xyz_float32,  ///< PointCloud2-like: x, y, z float32 at the offsets, point_step bytes apart
    depth_u16,    ///< one uint16 a pixel (host order), times depth_scale = metres (16UC1: 0.001)
    depth_f32     ///< one float32 a pixel, metres (32FC1)
  };
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int point_step = 0;  ///< bytes from one point to the next in a row (2 or 4 for a depth image)
  int row_step = 0;    ///< bytes from one row to the next
  int x_offset = 0;
  int y_offset = 4;
  int z_offset = 8;  ///< 0 for a depth image: the depth is the pixel
  Encoding encoding = Encoding::xyz_float32;
  float depth_scale = 0.001f;  ///< depth_u16: metres per unit
  /// Depth images: the pinhole of their pixel grid (x = (u - cx) z / fx, y = (v - cy) z / fy).
  float fx = 0.0f, fy = 0.0f, cx = 0.0f, cy = 0.0f;

  int size() const { return width * height; }
  bool isDepthImage() const { return encoding != Encoding::xyz_float32; }

  /// \brief A view of width x height points stored as 4 floats each (x, y, z, padding), row after row: the
  /// layout of the simulated camera's and of most drivers' PointCloud2 (point_step 16).
  static CloudView packedXyz(const float* points, int width, int height)
  {
    CloudView v;
    v.data = reinterpret_cast<const std::uint8_t*>(points);
    v.width = width;
    v.height = height;
    v.point_step = 16;
    v.row_step = 16 * width;
    return v;
  }

  /// \brief A view of a depth image: `step` bytes a row, one uint16 (times depth_scale, metres) or float32
  /// (metres) a pixel, with the pinhole intrinsics of its pixel grid.
  static CloudView depthImage(const void* data, int width, int height, int step, Encoding encoding, float fx, float fy,
                              float cx, float cy, float depth_scale = 0.001f)
  {
    CloudView v;
    v.data = static_cast<const std::uint8_t*>(data);
    v.width = width;
    v.height = height;
    v.encoding = encoding;
    v.point_step = encoding == Encoding::depth_u16 ? 2 : 4;
    v.row_step = step;
    v.x_offset = v.y_offset = v.z_offset = 0;
    v.depth_scale = depth_scale;
    v.fx = fx;
    v.fy = fy;
    v.cx = cx;
    v.cy = cy;
    return v;
  }

  /// \brief Empty string when the view can be read, else what is wrong with it.
  std::string validate() const
  {
    if (data == nullptr) return "no data";
    if (isDepthImage())
    {
      if (width <= 0 || height <= 1) return "depth image is empty";
      if (point_step != (encoding == Encoding::depth_u16 ? 2 : 4)) return "depth image pixel size is wrong";
      if (row_step < width * point_step) return "depth image step is smaller than width * pixel size";
      if (!(fx > 0.0f) || !(fy > 0.0f) || !std::isfinite(cx) || !std::isfinite(cy))
        return "depth image intrinsics are not set (camera_info K with fx, fy > 0)";
      if (encoding == Encoding::depth_u16 && !(depth_scale > 0.0f)) return "depth scale must be > 0";
      return std::string();
    }
    if (width <= 0 || height <= 1) return "cloud is not organized (height must be > 1)";
    if (point_step < 12) return "point_step is smaller than three float32 fields";
    if (row_step < width * point_step) return "row_step is smaller than width * point_step";
    const int max_off = point_step - 4;
    if (x_offset < 0 || y_offset < 0 || z_offset < 0 || x_offset > max_off || y_offset > max_off || z_offset > max_off)
      return "x/y/z offsets fall outside a point";
    return std::string();
  }

  float x(int index) const { return isDepthImage() ? point(index).x() : readFloat(index, x_offset); }
  float y(int index) const { return isDepthImage() ? point(index).y() : readFloat(index, y_offset); }
  float z(int index) const { return zAt(index % width, index / width); }
  /// \brief z (the depth, m) of pixel (u, v) in either layout, NaN where a depth image has no return.
  float zAt(int u, int v) const
  {
    if (isDepthImage()) return depthAt(u, v);
    float f;
    std::memcpy(&f, data + static_cast<std::size_t>(v) * row_step + static_cast<std::size_t>(u) * point_step + z_offset,
                sizeof(float));
    return f;
  }

  /// \brief The depth (m) of a depth image's pixel, NaN where invalid.
  float depthAt(int u, int v) const
  {
    const std::uint8_t* p = data + static_cast<std::size_t>(v) * row_step + static_cast<std::size_t>(u) * point_step;
    return depthFromBytes(p);
  }
  /// \brief The depth (m) a depth image's pixel bytes hold, NaN where invalid.
  float depthFromBytes(const std::uint8_t* p) const
  {
    return decodeDepth(p, encoding == Encoding::depth_u16, depth_scale);
  }
  /// \brief The point of pixel (u, v) at depth z (NaN z gives a NaN point). Multiplied by the reciprocals, in the
  /// order the chain's fast reader does, so both give the same floats.
  Eigen::Vector3f unproject(int u, int v, float z) const
  {
    const float inv_fx = 1.0f / fx, inv_fy = 1.0f / fy;
    return Eigen::Vector3f((static_cast<float>(u) - cx) * z * inv_fx, (static_cast<float>(v) - cy) * z * inv_fy, z);
  }

  /// \brief The point at organized index (may be NaN).
  Eigen::Vector3f point(int index) const
  {
    if (isDepthImage())
    {
      const int v = index / width, u = index - v * width;
      return unproject(u, v, depthAt(u, v));
    }
    return Eigen::Vector3f(readFloat(index, x_offset), readFloat(index, y_offset), readFloat(index, z_offset));
  }

  /// \brief True when all three coordinates are finite.
  bool isValid(int index) const
  {
    const Eigen::Vector3f p = point(index);
    return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
  }

private:
  float readFloat(int index, int offset) const
  {
    const int v = index / width;
    const int u = index - v * width;
    float f;
    std::memcpy(&f, data + static_cast<std::size_t>(v) * row_step + static_cast<std::size_t>(u) * point_step + offset,
                sizeof(float));
    return f;
  }
};

/// \brief Read-only view of a single-channel 8- or 16-bit label image (0 = background).
struct LabelView
{
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int step = 0;             ///< bytes per row
  int bytes_per_pixel = 2;  ///< 1 (mono8) or 2 (mono16, host byte order)

  /// \brief A view of width x height 16-bit labels stored row after row (no padding).
  static LabelView mono16(const std::uint16_t* labels, int width, int height)
  {
    LabelView v;
    v.data = reinterpret_cast<const std::uint8_t*>(labels);
    v.width = width;
    v.height = height;
    v.step = 2 * width;
    v.bytes_per_pixel = 2;
    return v;
  }

  std::string validate() const
  {
    if (data == nullptr) return "no data";
    if (width <= 0 || height <= 0) return "empty label image";
    if (bytes_per_pixel != 1 && bytes_per_pixel != 2) return "label image must be mono8 or mono16";
    if (step < width * bytes_per_pixel) return "label image step is smaller than its width";
    return std::string();
  }

  std::uint16_t at(int u, int v) const
  {
    const std::uint8_t* row = data + static_cast<std::size_t>(v) * step;
    if (bytes_per_pixel == 1) return row[u];
    std::uint16_t l;
    std::memcpy(&l, row + 2 * u, 2);
    return l;
  }
  std::uint16_t at(int index) const { return at(index % width, index / width); }
};

}  // namespace core
}  // namespace substation_perception
