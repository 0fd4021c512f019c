#pragma once
/// Loading and saving the true world of a simulation: a PNG (dark = occupied), an MRPT
/// .gridmap / .gridmap.gz (a serialized COccupancyGridMap2D), or rectangles from the config.

#include "app/Config.h"
#include "models/OccupancyWorld.h"
#include "models/WaypointNavigator.h"

#include <optional>
#include <string>
#include <vector>

namespace dpslam {

/// A route planned with the world (type = generated): where to start and where to drive.
struct WorldRoute {
  dpmap::Pose2 start;  ///< facing the first waypoint
  std::vector<models::Waypoint> waypoints;
  double length_m = 0;  ///< start to the last waypoint, straight segments
};

struct WorldAndRoute {
  models::OccupancyWorld world;
  std::optional<WorldRoute> route;  ///< only for type = generated
};

/// Reads the world described by `section`:
///   type = png | gridmap | rectangles | generated
///   png:        file, resolution_m, origin_x_m, origin_y_m, occupied_below (grey level 0-255:
///               pixels darker than this are occupied, default 128)
///   gridmap:    file, occupied_below_free_prob (MRPT cells hold P(free); default 0.5)
///   rectangles: resolution_m, bounds_m = "x0 y0 x1 y1" (the grid's extent), and any number of
///               rect_<name> = "x0 y0 x1 y1" (filled) and frame_<name> = "x0 y0 x1 y1 t"
///               (walls of thickness t inside the rectangle's outline)
///   generated:  kind = corridor | rooms | hall | loop | office | grid, seed (the world's own,
///               default 1), size_m = "W H" (outer size of the floor, default "20 12"),
///               resolution_m, corridor_width_m, wall_thickness_m, door_width_m,
///               route_clearance_m (models/WorldGenerator.h); also gives a route
/// A relative `file` is taken relative to the config file's folder. Errors (missing or
/// unreadable file, bad values) are UserErrors naming the file or the key.
models::OccupancyWorld loadWorld(Config& cfg, const std::string& section);
/// The same, with the generated route when there is one.
WorldAndRoute loadWorldAndRoute(Config& cfg, const std::string& section);

/// PNG of `path`, row 0 = the top (largest y), pixel (col, row) -> cell (col, height-1-row).
models::OccupancyWorld loadWorldPng(const std::string& path, double resolution_m, double origin_x_m,
                                    double origin_y_m, int occupied_below);
/// MRPT gridmap (plain or gzip-compressed serialization of a COccupancyGridMap2D), read by
/// readGridmap (GridmapReader.h): a header claiming a huge grid is an error, not an allocation.
models::OccupancyWorld loadWorldGridmap(const std::string& path, double occupied_below_free_prob);

/// PNG bytes of the world, the same layout loadWorldPng reads: occupied 0 (black), free 255.
std::string encodeWorldPng(const models::OccupancyWorld& world);
/// Writes an MRPT gridmap (gzip-compressed) of the world, atomically. For tests and tools.
void saveWorldGridmap(const std::string& path, const models::OccupancyWorld& world);

}  // namespace dpslam
