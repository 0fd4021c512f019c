#pragma once
/// Basic value types of the DP-Mapping core: poses, cell indices, node ids, the RNG.
/// The core has no I/O and no dependency beyond the standard library.

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace dpmap {

/// The one random engine of a run. Seeded once from the config and passed by reference.
using Rng = std::mt19937_64;

/// Thrown for invalid arguments at the core's boundary (P = 0, NaN pose, ...).
struct InvalidArgument : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// Normalises an angle to (-pi, pi].
inline double wrapAngle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0) a += 2.0 * kPi;
  return a - kPi;
}

/// A planar pose: position in metres and heading in radians, in the map (world) frame unless a
/// function says otherwise.
struct Pose2 {
  double x_m = 0;
  double y_m = 0;
  double theta_rad = 0;

  bool isFinite() const {
    return std::isfinite(x_m) && std::isfinite(y_m) && std::isfinite(theta_rad);
  }
  /// Composition this ⊕ d: d is expressed in this pose's frame.
  Pose2 compose(const Pose2& d) const {
    const double c = std::cos(theta_rad), s = std::sin(theta_rad);
    return {x_m + c * d.x_m - s * d.y_m, y_m + s * d.x_m + c * d.y_m,
            wrapAngle(theta_rad + d.theta_rad)};
  }
  /// Inverse composition ⊖: the pose `other` expressed in this pose's frame.
  Pose2 between(const Pose2& other) const {
    const double c = std::cos(theta_rad), s = std::sin(theta_rad);
    const double dx = other.x_m - x_m, dy = other.y_m - y_m;
    return {c * dx + s * dy, -s * dx + c * dy, wrapAngle(other.theta_rad - theta_rad)};
  }
};

inline void requireFinite(const Pose2& p, const char* what) {
  if (!p.isFinite()) throw InvalidArgument(std::string(what) + ": pose is not finite (NaN or inf)");
}

/// Integer index of a grid cell. The map is unbounded in both directions within int32.
struct CellIndex {
  int32_t x = 0;
  int32_t y = 0;
  friend bool operator==(CellIndex a, CellIndex b) { return a.x == b.x && a.y == b.y; }
  friend bool operator!=(CellIndex a, CellIndex b) { return !(a == b); }
  friend bool operator<(CellIndex a, CellIndex b) { return a.x != b.x ? a.x < b.x : a.y < b.y; }
};

/// Identifier of an ancestry-tree node. Ids are slots in the tree's node pool and are reused
/// after a node is deleted (a deleted node leaves no entry behind, so reuse is safe).
using NodeId = uint32_t;
inline constexpr NodeId kNoNode = std::numeric_limits<NodeId>::max();

/// Converts metric coordinates to cell indices for a square grid of a given resolution.
/// The grid is centred so that cell (0,0) covers [0, res) x [0, res).
class GridGeometry {
 public:
  explicit GridGeometry(double resolution_m) : res_(resolution_m), inv_(1.0 / resolution_m) {
    if (!(resolution_m > 0) || !std::isfinite(resolution_m))
      throw InvalidArgument("grid resolution must be a positive finite number of metres, got " +
                            std::to_string(resolution_m));
  }
  double resolution() const { return res_; }
  /// Cell containing the metric point (x, y). Throws if the cell is outside the int32 range.
  CellIndex cellOf(double x_m, double y_m) const {
    return {toIndex(x_m * inv_, "x"), toIndex(y_m * inv_, "y")};
  }
  /// Metric centre of a cell.
  double centerX(CellIndex c) const { return (c.x + 0.5) * res_; }
  double centerY(CellIndex c) const { return (c.y + 0.5) * res_; }

 private:
  static int32_t toIndex(double v, const char* axis) {
    const double f = std::floor(v);
    if (!(f >= static_cast<double>(std::numeric_limits<int32_t>::min()) &&
          f <= static_cast<double>(std::numeric_limits<int32_t>::max())))
      throw InvalidArgument(std::string("cell ") + axis + " index outside the int32 range");
    return static_cast<int32_t>(f);
  }
  double res_;
  double inv_;
};

}  // namespace dpmap
