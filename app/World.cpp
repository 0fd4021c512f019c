#include "app/World.h"

#include "app/GridmapReader.h"
#include "app/GzOutput.h"
#include "models/WorldGenerator.h"

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

std::string resolvePath(const Config& cfg, const std::string& file) {
  const fs::path p(file);
  if (p.is_absolute()) return file;
  const fs::path base = fs::path(cfg.origin()).parent_path();
  return (base / p).lexically_normal().string();
}

void requireFile(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw UserError(path + ": world file not found");
}

std::vector<double> numbers(Config& cfg, const std::string& s, const std::string& key,
                            size_t count) {
  const auto v = cfg.getDoubleList(s, key, {});
  if (v.size() != count)
    throw UserError(cfg.where(s, key) + ": expected " + std::to_string(count) + " numbers, got " +
                    std::to_string(v.size()));
  return v;
}

}  // namespace

models::OccupancyWorld loadWorldPng(const std::string& path, double resolution_m, double origin_x_m,
                                    double origin_y_m, int occupied_below) {
  requireFile(path);
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw UserError(path + ": cannot read the world image: " + e.what());
  }
  if (img.empty() || img.type() != CV_8UC1)
    throw UserError(path + ": cannot read the world image (not a PNG or corrupt)");
  models::OccupancyWorld w =
      models::OccupancyWorld::empty(resolution_m, origin_x_m, origin_y_m, img.cols, img.rows);
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c)
      if (img.at<uint8_t>(r, c) < occupied_below) w.set(c, img.rows - 1 - r, true);
  return w;
}

models::OccupancyWorld loadWorldGridmap(const std::string& path, double occupied_below_free_prob) {
  requireFile(path);
  const auto map = readGridmap(path);
  const mrpt::maps::COccupancyGridMap2D& grid = *map;
  const int nx = static_cast<int>(grid.getSizeX()), ny = static_cast<int>(grid.getSizeY());
  if (nx <= 0 || ny <= 0) throw UserError(path + ": the gridmap is empty");
  models::OccupancyWorld w =
      models::OccupancyWorld::empty(grid.getResolution(), grid.getXMin(), grid.getYMin(), nx, ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (grid.getCell(i, j) < occupied_below_free_prob) w.set(i, j, true);  // P(free) < thr
  return w;
}

models::OccupancyWorld loadWorld(Config& cfg, const std::string& s) {
  return loadWorldAndRoute(cfg, s).world;
}

WorldAndRoute loadWorldAndRoute(Config& cfg, const std::string& s) {
  const std::string type =
      cfg.getChoice(s, "type", "rectangles", {"png", "gridmap", "rectangles", "generated"});
  try {
    if (type == "generated") {
      models::WorldGeneratorOptions o;
      try {
        o.kind = models::worldKindFromName(cfg.requireString(s, "kind"));
      } catch (const dpmap::InvalidArgument& e) {
        throw UserError(cfg.where(s, "kind") + ": " + e.what());
      }
      o.seed = static_cast<uint64_t>(cfg.getInt(s, "seed", static_cast<long>(o.seed), 0));
      const auto size = cfg.getDoubleList(s, "size_m", {o.width_m, o.height_m});
      if (size.size() != 2)
        throw UserError(cfg.where(s, "size_m") + ": expected 2 numbers (W H, metres), got " +
                        std::to_string(size.size()));
      o.width_m = size[0];
      o.height_m = size[1];
      o.resolution_m = cfg.getDouble(s, "resolution_m", o.resolution_m, 0.01, 0.2);
      o.corridor_width_m = cfg.getDouble(s, "corridor_width_m", o.corridor_width_m, 1.2, 4.0);
      o.wall_thickness_m = cfg.getDouble(s, "wall_thickness_m", o.wall_thickness_m, 0.01, 1.0);
      o.door_width_m = cfg.getDouble(s, "door_width_m", o.door_width_m, 0.9, 2.0);
      o.route_clearance_m = cfg.getDouble(s, "route_clearance_m", o.route_clearance_m, 0, 2.0);
      try {
        o.validate();
      } catch (const dpmap::InvalidArgument& e) {
        const std::string msg = e.what();
        const std::string key = msg.substr(0, msg.find_first_of(" :"));
        const std::string prefix = key + ": ";
        throw UserError(cfg.where(s, key) + ": " +
                        (msg.rfind(prefix, 0) == 0 ? msg.substr(prefix.size()) : msg));
      }
      models::GeneratedWorld g = models::generateWorld(o);
      WorldAndRoute out;
      out.world = std::move(g.world);
      out.route = WorldRoute{g.start, g.waypoints, g.routeLength()};
      return out;
    }
    if (type == "png") {
      const std::string file = resolvePath(cfg, cfg.requireString(s, "file"));
      const double res = cfg.getDouble(s, "resolution_m", 0.05, 1e-4, 100);
      const double ox = cfg.getDouble(s, "origin_x_m", 0, -1e9, 1e9);
      const double oy = cfg.getDouble(s, "origin_y_m", 0, -1e9, 1e9);
      const int thr = static_cast<int>(cfg.getInt(s, "occupied_below", 128, 1, 256));
      return {loadWorldPng(file, res, ox, oy, thr), std::nullopt};
    }
    if (type == "gridmap") {
      const std::string file = resolvePath(cfg, cfg.requireString(s, "file"));
      const double thr = cfg.getDouble(s, "occupied_below_free_prob", 0.5, 0, 1);
      return {loadWorldGridmap(file, thr), std::nullopt};
    }
    const double res = cfg.getDouble(s, "resolution_m", 0.05, 1e-4, 100);
    if (!cfg.has(s, "bounds_m"))
      throw UserError(cfg.where(s, "bounds_m") + ": required key is missing");
    const auto b = numbers(cfg, s, "bounds_m", 4);
    if (!(b[2] > b[0] && b[3] > b[1]))
      throw UserError(cfg.where(s, "bounds_m") + ": expected x0 y0 x1 y1 with x1 > x0, y1 > y0");
    const int nx = static_cast<int>(std::ceil((b[2] - b[0]) / res - 1e-9));
    const int ny = static_cast<int>(std::ceil((b[3] - b[1]) / res - 1e-9));
    models::OccupancyWorld w = models::OccupancyWorld::empty(res, b[0], b[1], nx, ny);
    for (const std::string& key : cfg.keys(s)) {
      if (key.rfind("rect_", 0) == 0) {
        const auto r = numbers(cfg, s, key, 4);
        w.fillRectangle(r[0], r[1], r[2], r[3]);
      } else if (key.rfind("frame_", 0) == 0) {
        const auto r = numbers(cfg, s, key, 5);
        const double x0 = std::min(r[0], r[2]), x1 = std::max(r[0], r[2]);
        const double y0 = std::min(r[1], r[3]), y1 = std::max(r[1], r[3]);
        const double t = r[4];
        if (!(t > 0) || 2 * t > x1 - x0 || 2 * t > y1 - y0)
          throw UserError(cfg.where(s, key) + ": wall thickness must be > 0 and fit the frame");
        w.fillRectangle(x0, y0, x1, y0 + t);
        w.fillRectangle(x0, y1 - t, x1, y1);
        w.fillRectangle(x0, y0, x0 + t, y1);
        w.fillRectangle(x1 - t, y0, x1, y1);
      }
    }
    return {std::move(w), std::nullopt};
  } catch (const dpmap::InvalidArgument& e) {
    throw UserError(cfg.origin() + " [" + s + "]: " + e.what());
  }
}

std::string encodeWorldPng(const models::OccupancyWorld& world) {
  world.validate();
  cv::Mat img(world.height, world.width, CV_8UC1);
  for (int r = 0; r < world.height; ++r)
    for (int c = 0; c < world.width; ++c)
      img.at<uint8_t>(r, c) = world.occupiedCell(c, world.height - 1 - r) ? 0 : 255;
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", img, buf)) throw UserError("cannot encode the world as PNG");
  return std::string(buf.begin(), buf.end());
}

void saveWorldGridmap(const std::string& path, const models::OccupancyWorld& world) {
  world.validate();
  mrpt::maps::COccupancyGridMap2D grid(
      static_cast<float>(world.origin_x_m), static_cast<float>(world.maxX()),
      static_cast<float>(world.origin_y_m), static_cast<float>(world.maxY()),
      static_cast<float>(world.resolution_m));
  for (int j = 0; j < std::min<int>(world.height, static_cast<int>(grid.getSizeY())); ++j)
    for (int i = 0; i < std::min<int>(world.width, static_cast<int>(grid.getSizeX())); ++i)
      grid.setCell(i, j, world.occupiedCell(i, j) ? 0.0f : 1.0f);
  writeMrptGz(path, "gridmap", [&](mrpt::serialization::CArchive& arch) { arch << grid; });
}

}  // namespace dpslam
