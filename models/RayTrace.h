#pragma once
/// Grid traversal of a ray (Amanatides & Woo 1987): the cells a beam crosses, in order, with
/// the length of the beam inside each. Used by the penetration model (DP-SLAM 2.0), where a
/// cell's stopping probability depends on the length x traced through it.

#include "dpmap/Types.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dpslam::models {

/// Calls f(CellIndex cell, double enter_m, double exit_m) for every cell the segment from
/// (x0, y0) along unit direction (dx, dy) crosses, for distances [0, length_m]. Stops early if
/// f returns false.
template <class F>
void traceRay(const dpmap::GridGeometry& grid, double x0, double y0, double dx, double dy,
              double length_m, F&& f) {
  const double res = grid.resolution();
  dpmap::CellIndex c = grid.cellOf(x0, y0);
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double inv_dx = dx != 0 ? 1.0 / std::abs(dx) : kInf;
  const double inv_dy = dy != 0 ? 1.0 / std::abs(dy) : kInf;
  // Distance along the ray to the first vertical / horizontal cell boundary.
  const double bx = (dx > 0 ? (c.x + 1) * res - x0 : x0 - c.x * res);
  const double by = (dy > 0 ? (c.y + 1) * res - y0 : y0 - c.y * res);
  double t_max_x = dx != 0 ? bx * inv_dx : kInf;
  double t_max_y = dy != 0 ? by * inv_dy : kInf;
  const double t_delta_x = res * inv_dx, t_delta_y = res * inv_dy;
  double t = 0;
  while (t < length_m) {
    const double next = std::min({t_max_x, t_max_y, length_m});
    if (!f(c, t, next)) return;
    t = next;
    // Selects, not a branch: on an oblique ray the two kinds of step alternate irregularly,
    // and a mispredicted branch per cell cost loop5's weighting more than the reads.
    const bool in_x = t_max_x < t_max_y;
    c.x += in_x ? step_x : 0;
    c.y += in_x ? 0 : step_y;
    t_max_x += in_x ? t_delta_x : 0.0;
    t_max_y += in_x ? 0.0 : t_delta_y;
  }
}

}  // namespace dpslam::models
