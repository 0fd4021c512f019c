#include "models/WallLines.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace dpslam::models {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kDirections = 180;  ///< the Hough search's normal directions, a degree apart

using Points = std::vector<Eigen::Vector2f>;

/// The normal direction and offset of the line through most points: for each direction, the
/// offsets sorted and the window of width 2 * inlier holding most of them.
std::pair<double, double> houghPeak(const Points& pts, double inlier) {
  std::vector<double> rho(pts.size());
  std::size_t best = 0;
  std::pair<double, double> peak{0, 0};
  for (int k = 0; k < kDirections; ++k) {
    const double beta = k * kPi / kDirections, c = std::cos(beta), s = std::sin(beta);
    for (std::size_t i = 0; i < pts.size(); ++i) rho[i] = c * pts[i].x() + s * pts[i].y();
    std::sort(rho.begin(), rho.end());
    for (std::size_t lo = 0, hi = 0; lo < rho.size(); ++lo) {
      while (hi < rho.size() && rho[hi] - rho[lo] <= 2 * inlier) ++hi;
      if (hi - lo > best) {
        best = hi - lo;
        peak = {beta, 0.5 * (rho[lo] + rho[hi - 1])};
      }
    }
  }
  return peak;
}

}  // namespace

std::vector<WallLine> wallLines(const Points& points, const WallLineOptions& o) {
  std::vector<WallLine> lines;
  Points left = points;
  while (lines.size() < o.max_lines && left.size() >= o.min_points) {
    const auto [beta, rho0] = houghPeak(left, o.inlier_m);
    const double c = std::cos(beta), s = std::sin(beta);
    // The inliers along the line, and the longest run of them without a gap.
    std::vector<std::pair<double, std::size_t>> along;
    for (std::size_t i = 0; i < left.size(); ++i)
      if (std::abs(c * left[i].x() + s * left[i].y() - rho0) <= o.inlier_m)
        along.emplace_back(-s * left[i].x() + c * left[i].y(), i);
    std::sort(along.begin(), along.end());
    if (along.empty()) break;
    std::size_t run_lo = 0, run_hi = 0;  // [run_lo, run_hi) of `along`
    double run_length = -1;
    for (std::size_t lo = 0; lo < along.size();) {
      std::size_t hi = lo + 1;
      while (hi < along.size() && along[hi].first - along[hi - 1].first <= o.max_gap_m) ++hi;
      if (along[hi - 1].first - along[lo].first > run_length) {
        run_length = along[hi - 1].first - along[lo].first;
        run_lo = lo;
        run_hi = hi;
      }
      lo = hi;
    }
    if (run_hi - run_lo < o.min_points || run_length < o.min_length_m) break;
    // Total least squares over the run.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (std::size_t k = run_lo; k < run_hi; ++k) mean += left[along[k].second].cast<double>();
    const auto n = static_cast<double>(run_hi - run_lo);
    mean /= n;
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (std::size_t k = run_lo; k < run_hi; ++k) {
      const Eigen::Vector2d d = left[along[k].second].cast<double>() - mean;
      scatter += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    const Eigen::Vector2d dir = eig.eigenvectors().col(1);
    const double across = eig.eigenvalues()(0), spread = eig.eigenvalues()(1);  // sums
    const double rms = std::sqrt(std::max(0.0, across) / n);
    if (rms <= o.max_rms_m && spread > 0) {
      WallLine line;
      line.angle_rad = std::fmod(std::atan2(dir.y(), dir.x()) + 2 * kPi, kPi);
      // Var(angle) of a total least squares line: the across variance over the along sum.
      line.sigma_rad = std::max(o.min_sigma_rad, 2 * rms / std::sqrt(spread));
      line.length_m = run_length;
      line.points = run_hi - run_lo;
      lines.push_back(line);
    }
    // The run's points are taken out, kept or not, before the next line is sought.
    std::vector<bool> used(left.size(), false);
    for (std::size_t k = run_lo; k < run_hi; ++k) used[along[k].second] = true;
    Points rest;
    for (std::size_t i = 0; i < left.size(); ++i)
      if (!used[i]) rest.push_back(left[i]);
    left = std::move(rest);
  }
  return lines;
}

double rectilinearResidual(double angle, double axis) {
  const double q = kPi / 2;
  double r = std::fmod(angle - axis, q);
  if (r < -q / 2) r += q;
  if (r >= q / 2) r -= q;
  if (r < -q / 2) r += q;  // fmod of a negative difference
  return r;
}

double rectilinearAxis(const std::vector<double>& angles, const std::vector<double>& weights) {
  double sx = 0, sy = 0;
  for (std::size_t i = 0; i < angles.size(); ++i) {
    sx += weights[i] * std::cos(4 * angles[i]);
    sy += weights[i] * std::sin(4 * angles[i]);
  }
  const double axis = std::atan2(sy, sx) / 4;  // in (-pi/4, pi/4]
  return axis < 0 ? axis + kPi / 2 : axis;
}

}  // namespace dpslam::models
