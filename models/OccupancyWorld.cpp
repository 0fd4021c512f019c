#include "models/OccupancyWorld.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dpslam::models {

OccupancyWorld OccupancyWorld::empty(double resolution_m, double origin_x_m, double origin_y_m,
                                     int width, int height) {
  OccupancyWorld w;
  w.resolution_m = resolution_m;
  w.origin_x_m = origin_x_m;
  w.origin_y_m = origin_y_m;
  w.width = width;
  w.height = height;
  if (width <= 0 || height <= 0 || static_cast<long long>(width) * height > 400000000LL)
    throw dpmap::InvalidArgument("world grid size " + std::to_string(width) + " x " +
                                 std::to_string(height) + " cells is empty or too large");
  w.occupied.assign(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
  w.validate();
  return w;
}

void OccupancyWorld::validate() const {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m))
    throw dpmap::InvalidArgument("world resolution must be > 0 m");
  if (!std::isfinite(origin_x_m) || !std::isfinite(origin_y_m))
    throw dpmap::InvalidArgument("world origin must be finite");
  if (width <= 0 || height <= 0 ||
      occupied.size() != static_cast<size_t>(width) * static_cast<size_t>(height))
    throw dpmap::InvalidArgument("world grid size does not match its cells");
}

int OccupancyWorld::cellX(double x_m) const {
  const double f = std::floor((x_m - origin_x_m) / resolution_m);
  return static_cast<int>(std::clamp(f, -1e9, 1e9));
}
int OccupancyWorld::cellY(double y_m) const {
  const double f = std::floor((y_m - origin_y_m) / resolution_m);
  return static_cast<int>(std::clamp(f, -1e9, 1e9));
}

void OccupancyWorld::fillRectangle(double x0, double y0, double x1, double y1) {
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  // Cells overlapping the closed rectangle; a tiny margin keeps a rectangle that ends exactly
  // on a cell boundary from spilling into the next cell.
  const double eps = 1e-9;
  const int i0 = std::max(0, cellX(x0 + eps)), i1 = std::min(width - 1, cellX(x1 - eps));
  const int j0 = std::max(0, cellY(y0 + eps)), j1 = std::min(height - 1, cellY(y1 - eps));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) set(i, j, true);
}

double OccupancyWorld::castRay(double x_m, double y_m, double angle_rad, double max_range_m) const {
  const double inf = std::numeric_limits<double>::infinity();
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  // Ray in grid units.
  const double gx = (x_m - origin_x_m) / resolution_m, gy = (y_m - origin_y_m) / resolution_m;
  const double max_t = max_range_m / resolution_m;
  int i = static_cast<int>(std::floor(gx)), j = static_cast<int>(std::floor(gy));
  if (occupiedCell(i, j)) return 0.0;
  const int si = dx > 0 ? 1 : -1, sj = dy > 0 ? 1 : -1;
  const double tdx = dx != 0 ? std::fabs(1.0 / dx) : inf;
  const double tdy = dy != 0 ? std::fabs(1.0 / dy) : inf;
  double tx = dx != 0 ? ((dx > 0 ? (i + 1 - gx) : (gx - i)) * tdx) : inf;
  double ty = dy != 0 ? ((dy > 0 ? (j + 1 - gy) : (gy - j)) * tdy) : inf;
  for (;;) {
    double t;
    if (tx < ty) {
      t = tx;
      i += si;
      tx += tdx;
    } else {
      t = ty;
      j += sj;
      ty += tdy;
    }
    if (t > max_t) return inf;
    // Leaving the grid for good: nothing more to hit.
    if ((i < 0 && si < 0) || (i >= width && si > 0) || (j < 0 && sj < 0) || (j >= height && sj > 0))
      return inf;
    if (occupiedCell(i, j)) return t * resolution_m;
  }
}

double OccupancyWorld::clearance(double x_m, double y_m, double search_radius_m) const {
  const int r = static_cast<int>(std::ceil(search_radius_m / resolution_m)) + 1;
  const int ci = cellX(x_m), cj = cellY(y_m);
  double best = std::numeric_limits<double>::infinity();
  for (int j = std::max(0, cj - r); j <= std::min(height - 1, cj + r); ++j) {
    for (int i = std::max(0, ci - r); i <= std::min(width - 1, ci + r); ++i) {
      if (!occupiedCell(i, j)) continue;
      // Distance from the point to the cell's square.
      const double cx0 = origin_x_m + i * resolution_m, cy0 = origin_y_m + j * resolution_m;
      const double ddx = std::max({cx0 - x_m, 0.0, x_m - (cx0 + resolution_m)});
      const double ddy = std::max({cy0 - y_m, 0.0, y_m - (cy0 + resolution_m)});
      best = std::min(best, std::hypot(ddx, ddy));
    }
  }
  return best <= search_radius_m ? best : std::numeric_limits<double>::infinity();
}

size_t OccupancyWorld::occupiedCount() const {
  return static_cast<size_t>(std::count(occupied.begin(), occupied.end(), uint8_t{1}));
}

}  // namespace dpslam::models
