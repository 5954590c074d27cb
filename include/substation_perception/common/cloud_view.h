/// \file
/// \brief Zero-copy read access to an organized point cloud buffer and a label image buffer.
///
/// The core never owns or copies a frame: a CloudView points into the bytes of a
/// sensor_msgs/PointCloud2 (or any buffer with the same layout) and reads points in place.
/// Organized index = v * width + u.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

namespace substation_perception
{
namespace core
{
/// \brief Read-only view of an organized cloud of float32 x, y, z fields (camera optical frame, metres).
struct CloudView
{
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int point_step = 0;  ///< bytes from one point to the next in a row
  int row_step = 0;    ///< bytes from one row to the next
  int x_offset = 0;
  int y_offset = 4;
  int z_offset = 8;

  int size() const { return width * height; }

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

  /// \brief Empty string when the view can be read, else what is wrong with it.
  std::string validate() const
  {
    if (data == nullptr) return "no data";
    if (width <= 0 || height <= 1) return "cloud is not organized (height must be > 1)";
    if (point_step < 12) return "point_step is smaller than three float32 fields";
    if (row_step < width * point_step) return "row_step is smaller than width * point_step";
    const int max_off = point_step - 4;
    if (x_offset < 0 || y_offset < 0 || z_offset < 0 || x_offset > max_off || y_offset > max_off || z_offset > max_off)
      return "x/y/z offsets fall outside a point";
    return std::string();
  }

  float x(int index) const { return readFloat(index, x_offset); }
  float y(int index) const { return readFloat(index, y_offset); }
  float z(int index) const { return readFloat(index, z_offset); }

  /// \brief The point at organized index (may be NaN).
  Eigen::Vector3f point(int index) const { return Eigen::Vector3f(x(index), y(index), z(index)); }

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
