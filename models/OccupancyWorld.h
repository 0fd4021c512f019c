#pragma once
/// The true world of a simulation: a binary occupancy grid, free of any file format.

#include "dpmap/Types.h"

#include <cstdint>
#include <vector>

namespace dpslam::models {

/// Cell (i, j) covers [origin_x + i res, origin_x + (i+1) res) x [origin_y + j res, ...).
/// Row-major, j = 0 is the bottom row (smallest y). Everything outside the grid is free.
struct OccupancyWorld {
  double resolution_m = 0.05;
  double origin_x_m = 0;
  double origin_y_m = 0;
  int width = 0;                  ///< cells along x
  int height = 0;                 ///< cells along y
  std::vector<uint8_t> occupied;  ///< width * height, 1 = occupied

  /// An empty (all free) world of the given size; throws dpmap::InvalidArgument on bad sizes.
  static OccupancyWorld empty(double resolution_m, double origin_x_m, double origin_y_m, int width,
                              int height);

  void validate() const;  ///< sizes consistent, resolution > 0
  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < width && j < height; }
  bool occupiedCell(int i, int j) const {
    return inside(i, j) && occupied[static_cast<size_t>(j) * width + i] != 0;
  }
  void set(int i, int j, bool occ) {
    if (inside(i, j)) occupied[static_cast<size_t>(j) * width + i] = occ ? 1 : 0;
  }
  int cellX(double x_m) const;
  int cellY(double y_m) const;
  bool occupiedAt(double x_m, double y_m) const { return occupiedCell(cellX(x_m), cellY(y_m)); }
  bool insideMetric(double x_m, double y_m) const { return inside(cellX(x_m), cellY(y_m)); }
  double maxX() const { return origin_x_m + width * resolution_m; }
  double maxY() const { return origin_y_m + height * resolution_m; }

  /// Marks the axis-aligned rectangle [x0, x1] x [y0, y1] (any corner order) as occupied: every
  /// cell that overlaps it.
  void fillRectangle(double x0, double y0, double x1, double y1);

  /// Distance (m) from (x, y) along `angle_rad` to the first occupied cell boundary the ray
  /// enters, or +infinity if none within `max_range_m` (exact grid traversal, Amanatides & Woo).
  /// A start inside an occupied cell gives 0.
  double castRay(double x_m, double y_m, double angle_rad, double max_range_m) const;

  /// Distance from (x, y) to the nearest occupied cell (0 if inside one); +infinity if none
  /// within `search_radius_m`.
  double clearance(double x_m, double y_m, double search_radius_m) const;
  /// True if a disc of `radius_m` at (x, y) overlaps an occupied cell.
  bool discCollides(double x_m, double y_m, double radius_m) const {
    return clearance(x_m, y_m, radius_m) < radius_m;
  }
  size_t occupiedCount() const;
};

}  // namespace dpslam::models
