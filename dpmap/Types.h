#pragma once
/// Basic value types of the DP-Mapping core: poses, cell indices, node ids, the RNG.
/// The core has no I/O and no dependency beyond the standard library.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace dpmap {

/// The one random engine of a run: xoshiro256** (Blackman & Vigna), a UniformRandomBitGenerator
/// that works with every <random> distribution. Seeded once from the config and passed by
/// reference. Unlike std::mt19937_64 it is cheap to seed (32 bytes of state), so the filter can
/// give every particle its own stream per step and stay bit-identical for any thread count.
class Rng {
 public:
  using result_type = uint64_t;
  explicit Rng(uint64_t seed = 1) { this->seed(seed); }
  void seed(uint64_t seed) {
    for (auto& w : s_) w = splitmix64(seed);
  }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<uint64_t>::max(); }
  result_type operator()() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform double in [0, 1).
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  /// An independent stream derived from this generator's seed material and `stream` (used for
  /// per-particle streams; does not advance this generator).
  Rng fork(uint64_t stream) const {
    Rng r;
    uint64_t x = s_[0] ^ (s_[3] + 0x9E3779B97F4A7C15ULL * (stream + 1));
    for (auto& w : r.s_) w = splitmix64(x);
    return r;
  }
  friend bool operator==(const Rng& a, const Rng& b) {
    return a.s_[0] == b.s_[0] && a.s_[1] == b.s_[1] && a.s_[2] == b.s_[2] && a.s_[3] == b.s_[3];
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t splitmix64(uint64_t& x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  uint64_t s_[4]{};
};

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

/// N values of T left uninitialised (T's default member initialisers are not run): scratch
/// buffers on hot paths that are always written before they are read. T must be trivially
/// destructible.
template <class T, std::size_t N>
union Scratch {
  Scratch() {}
  T v[N];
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
    // floor(v) is in the int32 range exactly when v is in [-2^31, 2^31) (NaN is not).
    if (!(v >= -2147483648.0 && v < 2147483648.0))
      throw InvalidArgument(std::string("cell ") + axis + " index outside the int32 range");
    // floor without a call to the library's floor (x86-64 without SSE4.1 has no rounding
    // instruction; this was most of the thesis sonar model's time): truncate toward zero, then
    // step down where that rounded a negative value up.
    const auto t = static_cast<int64_t>(v);
    return static_cast<int32_t>(t - (static_cast<double>(t) > v ? 1 : 0));
  }
  double res_;
  double inv_;
};

}  // namespace dpmap
