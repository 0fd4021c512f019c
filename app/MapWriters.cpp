#include "app/MapWriters.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/GzOutput.h"

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>

#include <octomap/OcTree.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fcntl.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

void GridExport::validate(const std::string& what) const {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m))
    throw UserError(what + ": map resolution must be a positive number of metres");
  if (!std::isfinite(origin_x_m) || !std::isfinite(origin_y_m))
    throw UserError(what + ": map origin is not finite");
  if (width <= 0 || height <= 0)
    throw UserError(what + ": map is empty (" + std::to_string(width) + " x " +
                    std::to_string(height) + " cells)");
  if (p_occupied.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    throw UserError(what + ": map has " + std::to_string(p_occupied.size()) + " values for " +
                    std::to_string(width) + " x " + std::to_string(height) + " cells");
  for (float p : p_occupied)
    if (std::isnan(p) || p > 1.0f)
      throw UserError(what + ": map holds a cell value that is NaN or > 1");
}

namespace {

/// Sends stderr (fd 2) to /dev/null while it lives.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

/// Grey image, north up: image row r shows grid row height-1-r.
cv::Mat greyImage(const GridExport& g) {
  cv::Mat img(g.height, g.width, CV_8UC1);
  for (int y = 0; y < g.height; ++y) {
    auto* row = img.ptr<unsigned char>(g.height - 1 - y);
    for (int x = 0; x < g.width; ++x) {
      const float p = g.at(x, y);
      row[x] =
          p < 0 ? 128
                : static_cast<unsigned char>(std::lround(255.0 * (1.0 - static_cast<double>(p))));
    }
  }
  return img;
}

/// Encodes in memory (OpenCV picks the codec by extension, and the temporary name has none),
/// then writes atomically.
void writeImage(const std::string& path, const cv::Mat& img, const std::string& ext) {
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(ext, img, bytes);
  } catch (const cv::Exception& e) {
    throw UserError(path + ": cannot encode image: " + e.what());
  }
  if (!ok) throw UserError(path + ": cannot encode image as " + ext);
  writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

/// Sub-pixel position of a world point in the north-up image (fixed point, 4 fractional bits).
cv::Point toPixel(const GridExport& g, const dpmap::Pose2& p) {
  const double u = (p.x_m - g.origin_x_m) / g.resolution_m - 0.5;
  const double v = g.height - (p.y_m - g.origin_y_m) / g.resolution_m - 0.5;
  return {static_cast<int>(std::lround(u * 16)), static_cast<int>(std::lround(v * 16))};
}

void drawPath(cv::Mat& img, const GridExport& g, const std::vector<dpmap::Pose2>& poses,
              const cv::Scalar& colour) {
  if (poses.empty()) return;
  const int thickness = std::max(1, std::min(img.cols, img.rows) / 400);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    if (!poses[i - 1].isFinite() || !poses[i].isFinite()) continue;
    cv::line(img, toPixel(g, poses[i - 1]), toPixel(g, poses[i]), colour, thickness, cv::LINE_AA,
             4);
  }
  if (poses.front().isFinite())
    cv::circle(img, toPixel(g, poses.front()), 3 * thickness * 16, colour, cv::FILLED, cv::LINE_AA,
               4);
}

}  // namespace

void writeMapPng(const std::string& path, const GridExport& grid) {
  grid.validate(path);
  writeImage(path, greyImage(grid), ".png");
}

void writeMapWithPathPng(const std::string& path, const GridExport& grid,
                         const std::vector<dpmap::Pose2>& path_poses,
                         const std::vector<dpmap::Pose2>* second_path) {
  grid.validate(path);
  cv::Mat colour;
  cv::cvtColor(greyImage(grid), colour, cv::COLOR_GRAY2BGR);
  if (second_path) drawPath(colour, grid, *second_path, cv::Scalar(255, 0, 0));  // blue
  drawPath(colour, grid, path_poses, cv::Scalar(0, 0, 255));                     // red, on top
  writeImage(path, colour, ".png");
}

void writeGridmapGz(const std::string& path, const GridExport& grid) {
  grid.validate(path);
  mrpt::maps::COccupancyGridMap2D map;
  const double r = grid.resolution_m;
  map.setSize(static_cast<float>(grid.origin_x_m),
              static_cast<float>(grid.origin_x_m + grid.width * r),
              static_cast<float>(grid.origin_y_m),
              static_cast<float>(grid.origin_y_m + grid.height * r), static_cast<float>(r), 0.5f);
  // setSize rounds the limits to multiples of the resolution: index cells by the size it chose,
  // filling from cell (0,0) so the map holds exactly our cells.
  const int w = std::min<int>(grid.width, static_cast<int>(map.getSizeX()));
  const int h = std::min<int>(grid.height, static_cast<int>(map.getSizeY()));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float p = grid.at(x, y);
      map.setCell(x, y, p < 0 ? 0.5f : 1.0f - p);  // MRPT cells hold P(free)
    }
  writeMrptGz(
      path, "gridmap", [&](mrpt::serialization::CArchive& arch) { arch << map; }, 1);
}

void writePgmYaml(const std::string& pgm_path, const std::string& yaml_path,
                  const GridExport& grid) {
  grid.validate(pgm_path);
  cv::Mat img(grid.height, grid.width, CV_8UC1);
  for (int y = 0; y < grid.height; ++y) {
    auto* row = img.ptr<unsigned char>(grid.height - 1 - y);
    for (int x = 0; x < grid.width; ++x) {
      const double p = static_cast<double>(grid.at(x, y));
      row[x] = p >= kOccupiedThreshold ? 0 : (p >= 0 && p <= kFreeThreshold) ? 254 : 205;
    }
  }
  writeImage(pgm_path, img, ".pgm");
  const fs::path pgm(pgm_path), yaml(yaml_path);
  std::error_code ec;
  const bool same_dir =
      fs::equivalent(fs::absolute(pgm).parent_path(), fs::absolute(yaml).parent_path(), ec);
  const std::string image = same_dir ? pgm.filename().string() : fs::absolute(pgm).string();
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "resolution: %.9g\norigin: [%.9f, %.9f, 0.0]\nnegate: 0\noccupied_thresh: %.3g\n"
                "free_thresh: %.3g\n",
                grid.resolution_m, grid.origin_x_m, grid.origin_y_m, kOccupiedThreshold,
                kFreeThreshold);
  writeFileAtomic(yaml_path, "image: " + image + "\n" + buf);
}

void writeOctomapBt(const std::string& path, const GridExport& grid, double height_m,
                    bool include_free) {
  grid.validate(path);
  if (!(height_m > 0) || !std::isfinite(height_m))
    throw UserError(path + ": OctoMap extrusion height must be > 0 m");
  const double r = grid.resolution_m;
  octomap::OcTree tree(r);
  const int layers = std::max(1, static_cast<int>(std::ceil(height_m / r - 1e-9)));
  // Columns are added in square blocks and the tree pruned as it grows: uniform blocks collapse
  // into single nodes, so memory follows the pruned tree, not every voxel (at 1 cm, 0.5 m of
  // height is 50 voxels a cell: unpruned, a room-sized map took 490 MB).
  constexpr int kBlock = 64;
  std::size_t since_prune = 0, pruned_nodes = 0;
  for (int by = 0; by < grid.height; by += kBlock)
    for (int bx = 0; bx < grid.width; bx += kBlock) {
      for (int y = by; y < std::min(by + kBlock, grid.height); ++y)
        for (int x = bx; x < std::min(bx + kBlock, grid.width); ++x) {
          const double p = static_cast<double>(grid.at(x, y));
          const bool occupied = p >= kOccupiedThreshold;
          const bool free = include_free && p >= 0 && p <= kFreeThreshold;
          if (!occupied && !free) continue;
          const double cx = grid.origin_x_m + (x + 0.5) * r;
          const double cy = grid.origin_y_m + (y + 0.5) * r;
          for (int k = 0; k < layers; ++k)
            tree.updateNode(octomap::point3d(static_cast<float>(cx), static_cast<float>(cy),
                                             static_cast<float>((k + 0.5) * r)),
                            occupied, true);
          since_prune += static_cast<std::size_t>(layers);
        }
      // Pruning visits the whole tree: prune once the voxels added since the last pruning
      // outnumber the nodes it left, so that the total cost stays linear.
      if (since_prune > std::max<std::size_t>(100000, pruned_nodes)) {
        tree.updateInnerOccupancy();
        tree.prune();
        pruned_nodes = tree.size();
        since_prune = 0;
      }
    }
  tree.updateInnerOccupancy();
  tree.prune();
  std::ostringstream out;
  bool ok = false;
  {
    // Debian's liboctomap is built with its debug messages on: writeBinaryConst prints
    // " done." on stderr, a stray line among dpslam's one-line messages.
    const QuietStderr quiet;
    ok = tree.writeBinaryConst(out);
  }
  if (!ok) throw UserError(path + ": cannot serialise the OctoMap");
  writeFileAtomic(path, out.str());
}

}  // namespace dpslam
