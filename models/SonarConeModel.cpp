#include "models/SonarConeModel.h"

#include "models/CellSums.h"
#include "models/RayTrace.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace dpslam::models {
namespace {
constexpr double kPi = 3.14159265358979323846;
/// A cell that stops every ray crossing it has opacity 1 / crossing: P(stop) = 1 - 1/e.
const double kStopAtCertain = 1.0 - std::exp(-1.0);
/// arc_posterior: the prior that a cell the map does not know is a surface.
constexpr double kUnknownSurfacePrior = 0.1;
void require(bool ok, const std::string& what) {
  if (!ok) throw dpmap::InvalidArgument(what);
}
/// Offsets of n rays spread evenly across an aperture, both edges included (the axis for one).
double rayOffset(int k, int n, double aperture_rad) {
  return n > 1 ? -0.5 * aperture_rad + aperture_rad * k / (n - 1) : 0.0;
}
}  // namespace

void SonarConeOptions::validate() const {
  require(resolution_m > 0 && std::isfinite(resolution_m), "resolution_m must be > 0");
  require(sigma_m > 0 && std::isfinite(sigma_m), "sigma_m must be > 0");
  require(cone_rays >= 1 && cone_rays <= 64, "cone_rays must be in [1, 64]");
  require(max_insert_rays >= 1 && max_insert_rays <= 1024, "max_insert_rays must be in [1, 1024]");
  require(outlier_probability >= 0 && outlier_probability < 1,
          "outlier_probability must be in [0, 1)");
  require(unknown_stop_per_m > 0 && std::isfinite(unknown_stop_per_m),
          "unknown_stop_per_m must be > 0");
  require(free_margin_sigmas >= 0 && free_margin_sigmas <= 20,
          "free_margin_sigmas must be in [0, 20]");
  require(no_return_free_m >= 0 && std::isfinite(no_return_free_m),
          "no_return_free_m must be >= 0");
  require(insert_max_outlier_posterior >= 0 && insert_max_outlier_posterior <= 1,
          "insert_max_outlier_posterior must be in [0, 1]");
}

SonarConeModel::SonarConeModel(const SonarConeOptions& o, const RangeScanData& scan)
    : o_(o), grid_(o.resolution_m), scan_(scan) {
  o_.validate();
  for (const RangeBeam& b : scan_.beams)
    sensors_.push_back(
        {b.origin.x_m, b.origin.y_m, std::cos(b.origin.theta_rad), std::sin(b.origin.theta_rad)});
  const int n = scan_.cone_aperture_rad > 0 ? o_.cone_rays : 1;
  for (int k = 0; k < n; ++k) {
    const double off = rayOffset(k, n, scan_.cone_aperture_rad);
    offsets_c_.push_back(std::cos(off));
    offsets_s_.push_back(std::sin(off));
  }
}

void SonarConeModel::rayPassProbabilities(double wx, double wy, double wc, double ws, double length,
                                          const dpmap::MapView<dpmap::PenetrationCell>& map,
                                          double* cone_survival, std::size_t bins) const {
  // The cells first (the trace does not depend on the map), then their values in batches.
  thread_local std::vector<dpmap::CellIndex> cells;
  thread_local std::vector<double> enters, exits;
  const std::size_t most = 2 * static_cast<std::size_t>(length / o_.resolution_m) + 4;
  if (cells.size() < most) {
    cells.resize(most);
    enters.resize(most);
    exits.resize(most);
  }
  std::size_t count = 0;
  traceRay(grid_, wx, wy, wc, ws, length, [&](dpmap::CellIndex c, double t0, double t1) {
    cells[count] = c;
    enters[count] = t0;
    exits[count++] = t1;
    return count < most;
  });
  constexpr std::size_t kBatch = 16;
  dpmap::Scratch<dpmap::PenetrationCell, kBatch> value_buffer;
  dpmap::PenetrationCell* values = value_buffer.v;
  bool known[kBatch], skip[kBatch];
  const double inv_res = 1.0 / o_.resolution_m;
  double reach = 1.0;
  std::size_t bin = 0;  // bins before `bin` already hold this ray's survival
  for (std::size_t at = 0; at < count && reach > 1e-12; at += kBatch) {
    const std::size_t n = std::min(kBatch, count - at);
    map.readValuesOrSkip(&cells[at], n, values, known, skip);
    for (std::size_t i = 0; i < n && reach > 1e-12; ++i) {
      if (skip[i]) continue;  // transparent in every map: the ray passes for sure
      const dpmap::PenetrationCell& cell = values[i];
      const bool seen = known[i] && cell.d_m > 0;
      if (seen && cell.h == 0) continue;
      const double t0 = enters[at + i], t1 = exits[at + i];
      const double opacity = seen ? cell.h / cell.d_m : o_.unknown_stop_per_m;
      const double p_stop = 1.0 - std::exp(-(t1 - t0) * opacity);
      // The stop is placed in the bin of the crossing's middle.
      const auto b = std::min(bins, static_cast<std::size_t>(0.5 * (t0 + t1) * inv_res));
      for (; bin < b; ++bin) cone_survival[bin] *= reach;
      reach *= 1.0 - p_stop;
    }
  }
  if (reach <= 1e-12) reach = 0;
  for (; bin < bins; ++bin) cone_survival[bin] *= reach;
}

double SonarConeModel::readingLikelihood(double wx, double wy, double wc, double ws, double range,
                                         const dpmap::MapView<dpmap::PenetrationCell>& map) const {
  const double max_r = scan_.max_range_m > 0 ? scan_.max_range_m : range + 1.0;
  const double margin = 3.0 * o_.sigma_m;
  const double length = std::min(range + margin, max_r);
  const auto bins = static_cast<std::size_t>(length / o_.resolution_m) + 1;
  thread_local std::vector<double> survival;  // P(no ray of the cone stopped by bin b's end)
  survival.assign(bins, 1.0);
  for (std::size_t k = 0; k < offsets_c_.size(); ++k) {
    const double c = wc * offsets_c_[k] - ws * offsets_s_[k];
    const double s = ws * offsets_c_[k] + wc * offsets_s_[k];
    rayPassProbabilities(wx, wy, c, s, length, map, survival.data(), bins);
  }
  // The first echo of the cone is in bin b with probability survival[b-1] - survival[b].
  const double inv_2s2 = 1.0 / (2 * o_.sigma_m * o_.sigma_m);
  const double norm = 1.0 / (std::sqrt(2 * kPi) * o_.sigma_m);
  const auto first = static_cast<std::size_t>(std::max(0.0, range - margin) / o_.resolution_m);
  double p = 0;
  for (std::size_t b = first; b < bins; ++b) {
    const double before = b == 0 ? 1.0 : survival[b - 1];
    const double e = range - (static_cast<double>(b) + 0.5) * o_.resolution_m;
    p += (before - survival[b]) * norm * std::exp(-e * e * inv_2s2);
  }
  return (1 - o_.outlier_probability) * p + o_.outlier_probability / max_r;
}

std::size_t SonarConeModel::PoseKeyHash::operator()(const PoseKey& k) const {
  const std::hash<double> h;
  return h(k.x) ^ (h(k.y) * 0x9E3779B97F4A7C15ull) ^ (h(k.theta) * 0xC2B2AE3D27D4EB4Full);
}

double SonarConeModel::weigh(const dpmap::Pose2& pose,
                             const dpmap::MapView<dpmap::PenetrationCell>& map,
                             std::vector<uint8_t>* written) const {
  double ll = 0;
  const double pc = std::cos(pose.theta_rad), ps = std::sin(pose.theta_rad);
  const double max_r = scan_.max_range_m;
  if (written) written->assign(scan_.beams.size(), 1);
  for (std::size_t i = 0; i < scan_.beams.size(); ++i) {
    const RangeBeam& b = scan_.beams[i];
    if (b.no_return) continue;  // silence is no evidence (specular walls)
    double wx, wy, wc, ws;
    sensors_[i].place(pose, pc, ps, wx, wy, wc, ws);
    const double p = readingLikelihood(wx, wy, wc, ws, b.range_m, map);
    ll += std::log(p);
    // The outlier component's share of p (its posterior), as readingLikelihood mixes it in.
    const double outlier = o_.outlier_probability / (max_r > 0 ? max_r : b.range_m + 1.0);
    if (written && outlier > o_.insert_max_outlier_posterior * p) (*written)[i] = 0;
  }
  return ll;
}

double SonarConeModel::logLikelihood(const dpmap::Pose2& pose,
                                     const dpmap::MapView<dpmap::PenetrationCell>& map) const {
  if (!(o_.insert_max_outlier_posterior < 1)) return weigh(pose, map, nullptr);
  std::vector<uint8_t> written;
  const double ll = weigh(pose, map, &written);
  const std::lock_guard<std::mutex> lock(written_mutex_);
  written_[{pose.x_m, pose.y_m, pose.theta_rad}] = std::move(written);
  return ll;
}

std::vector<uint8_t> SonarConeModel::writtenReadings(
    const dpmap::Pose2& pose, const dpmap::MapView<dpmap::PenetrationCell>& map) const {
  if (!(o_.insert_max_outlier_posterior < 1)) return std::vector<uint8_t>(scan_.beams.size(), 1);
  {
    const std::lock_guard<std::mutex> lock(written_mutex_);
    const auto it = written_.find({pose.x_m, pose.y_m, pose.theta_rad});
    if (it != written_.end()) return it->second;
  }
  std::vector<uint8_t> written;
  weigh(pose, map, &written);
  return written;
}

void SonarConeModel::insert(const dpmap::Pose2& pose,
                            dpmap::MapUpdate<dpmap::PenetrationCell>& map) const {
  struct Sum {
    double d_m = 0, h = 0;
  };
  struct ArcEnd {
    dpmap::CellIndex cell;
    double length_m;  // of the ray inside the cell
    double weight;    // P(this ray's end is the surface that answered)
  };
  thread_local CellSums<Sum> sums;  // insert() runs in the filter's threads at once
  thread_local std::vector<ArcEnd> arc;
  sums.clear();
  // A pose that was never weighed (the first scan, written into the shared map) is weighed
  // here against the map before the insert.
  struct Before final : dpmap::MapView<dpmap::PenetrationCell> {
    const dpmap::MapUpdate<dpmap::PenetrationCell>& update;
    explicit Before(const dpmap::MapUpdate<dpmap::PenetrationCell>& u) : update(u) {}
    const dpmap::PenetrationCell* read(dpmap::CellIndex c) const override {
      return update.before(c);
    }
  };
  const std::vector<uint8_t> written = writtenReadings(pose, Before(map));
  const double pc = std::cos(pose.theta_rad), ps = std::sin(pose.theta_rad);
  const double ap = scan_.cone_aperture_rad;
  for (std::size_t i = 0; i < scan_.beams.size(); ++i) {
    const RangeBeam& b = scan_.beams[i];
    if (!written[i]) continue;  // an outlier by the particle's map
    // arc_posterior: the arc is put in the cells whose centres are the first behind the
    // surface (the surface at the range, the next centre along the ray half a cell further on
    // average), the cells the matter behind the surface covers.
    const double length = b.no_return
                              ? std::min(o_.no_return_free_m, scan_.max_range_m)
                              : b.range_m + (o_.arc_posterior ? 0.5 * o_.resolution_m : 0.0);
    if (!(length > 0)) continue;
    const double free_end = b.no_return ? length : b.range_m - o_.free_margin_sigmas * o_.sigma_m;
    // Neighbouring rays at most a cell apart on the arc, and at least the likelihood's rays.
    const int n = ap > 0
                      ? std::clamp(static_cast<int>(std::ceil(ap * length / o_.resolution_m)) + 1,
                                   std::min(o_.cone_rays, o_.max_insert_rays), o_.max_insert_rays)
                      : 1;
    double wx, wy, wc, ws;
    sensors_[i].place(pose, pc, ps, wx, wy, wc, ws);
    arc.clear();
    for (int k = 0; k < n; ++k) {
      const double off = rayOffset(k, n, ap);
      const double oc = std::cos(off), os = std::sin(off);
      const double c = wc * oc - ws * os, s = ws * oc + wc * os;
      traceRay(grid_, wx, wy, c, s, length, [&](dpmap::CellIndex cell, double t0, double t1) {
        if (!b.no_return && t1 >= length)
          arc.push_back({cell, t1 - t0, 0.0});
        else if (t0 < free_end)
          sums.at(cell).d_m += std::min(t1, free_end) - t0;
        return true;
      });
    }
    if (arc.empty()) continue;
    // The reading says that the cone met a surface at its range, and each ray that reached
    // a surface stopped there. One ray answered first: the one ending in cell i with
    // probability w_i / sum w, w_i its cell's prior of stopping a ray that reaches it (from
    // the particle's map, scaled so that a cell stopping every ray is certain; from
    // unknown_stop_per_m where the map knows nothing). That ray stopped for sure, every other
    // ray with its prior (Konolige 1997's use of the map to explain a reading). The stop a cell
    // gets is then first_i + (1 - first_i) w_i: a wall seen square-on soon stops every ray of
    // the arc, while a phantom on the arc keeps a share that readings crossing it clear.
    double total = 0, none = 1;
    for (ArcEnd& e : arc) {
      const dpmap::PenetrationCell* v = map.before(e.cell);
      const bool known = v && v->d_m > 0;
      if (o_.arc_posterior && !known) {
        e.weight = kUnknownSurfacePrior;
      } else {
        const double opacity = known ? v->h / v->d_m : o_.unknown_stop_per_m;
        e.weight = std::min(1.0, (1.0 - std::exp(-e.length_m * opacity)) / kStopAtCertain);
      }
      total += e.weight;
      none *= 1.0 - e.weight;
    }
    if (o_.arc_posterior) {
      for (ArcEnd& e : arc) {
        Sum& sum = sums.at(e.cell);
        sum.d_m += e.length_m;
        sum.h += none < 1 ? std::min(1.0, e.weight / (1.0 - none))
                          : 1.0 / static_cast<double>(arc.size());
      }
      continue;
    }
    for (ArcEnd& e : arc) {
      Sum& sum = sums.at(e.cell);
      sum.d_m += e.length_m;
      const double first = total > 0 ? e.weight / total : 1.0 / static_cast<double>(arc.size());
      sum.h += first + (1.0 - first) * e.weight;
    }
  }
  addPenetrationDeltas(sums, map);
}

}  // namespace dpslam::models
