#include "dpmap/PoseOrder.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace dpmap {
namespace {

constexpr int kBits = 21;  // three coordinates in 63 bits
constexpr double kMaxLevel = (1u << kBits) - 1;
constexpr double kHeadingLeverM = 1.0;  // a heading counts as the displacement it causes at 1 m

/// The low 21 bits of v, spread to every third bit (bit i goes to bit 3i).
uint64_t spread3(uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

std::array<double, 3> coordinates(const Pose2& p) {
  constexpr double kTwoPi = 6.283185307179586;
  return {p.x_m, p.y_m, std::remainder(p.theta_rad, kTwoPi) * kHeadingLeverM};
}

}  // namespace

const std::vector<std::size_t>& PoseOrder::of(const std::vector<Pose2>& poses) {
  std::array<double, 3> lo{}, hi{};
  lo.fill(HUGE_VAL);
  hi.fill(-HUGE_VAL);
  for (const Pose2& p : poses) {
    const auto v = coordinates(p);
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], v[d]);
      hi[d] = std::max(hi[d], v[d]);
    }
  }
  double extent = 0;
  for (int d = 0; d < 3; ++d) extent = std::max(extent, hi[d] - lo[d]);
  // One scale for all three coordinates (all in metres).
  const double scale = extent > 0 && std::isfinite(extent) ? kMaxLevel / extent : 0;
  keyed_.resize(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto v = coordinates(poses[i]);
    uint64_t key = 0;
    for (int d = 0; d < 3; ++d) {
      const double level = std::clamp((v[d] - lo[d]) * scale, 0.0, kMaxLevel);
      key |= spread3(static_cast<uint64_t>(level)) << d;
    }
    keyed_[i] = {key, i};
  }
  std::sort(keyed_.begin(), keyed_.end());
  order_.resize(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) order_[i] = keyed_[i].second;
  return order_;
}

}  // namespace dpmap
