#pragma once
/// An MRPT gridmap file whose header claims a grid far larger than the file: MRPT sizes the
/// grid from the header and allocates it before it reads a cell.

#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace dpslam::test {

/// Writes at `path` a plain (not gzipped) gridmap of a few cells whose header says it holds
/// `cells` x `cells` of them: both size fields and the extent (x_max, y_max) are set to that.
/// Returns "" if the header is not where MRPT 2's format puts it.
inline std::string gridmapClaimingCells(const std::filesystem::path& path, uint32_t cells) {
  const float res = 0.05f;
  {
    mrpt::maps::COccupancyGridMap2D grid(0.0f, 0.5f, 0.0f, 0.5f, res);
    mrpt::io::CFileOutputStream f(path.string());
    auto archive = mrpt::serialization::archiveFrom(f);
    archive << grid;
  }
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Class name, then the version byte and the bits-per-cell byte, then size_x, size_y (uint32)
  // and x_min, x_max, y_min, y_max, resolution (float).
  const std::string name = "COccupancyGridMap2D";
  const auto name_at = bytes.find(name);
  if (name_at == std::string::npos) return "";
  const std::size_t at = name_at + name.size() + 2;
  if (bytes.size() < at + 28) return "";
  uint32_t size_x = 0;
  float x_min = 0, resolution = 0;
  std::memcpy(&size_x, &bytes[at], 4);
  std::memcpy(&x_min, &bytes[at + 8], 4);
  std::memcpy(&resolution, &bytes[at + 24], 4);
  if (size_x != 10 || x_min != 0.0f || resolution != res) return "";
  const float extent = static_cast<float>(cells) * res;
  std::memcpy(&bytes[at], &cells, 4);
  std::memcpy(&bytes[at + 4], &cells, 4);
  std::memcpy(&bytes[at + 12], &extent, 4);
  std::memcpy(&bytes[at + 20], &extent, 4);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  return path.string();
}

}  // namespace dpslam::test
