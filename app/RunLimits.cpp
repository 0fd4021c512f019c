#include "app/RunLimits.h"

#include "app/Json.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace dpslam {

namespace {

std::string metres(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g m", v);
  return buf;
}

/// A cgroup memory limit in bytes (v2 memory.max, or v1 memory.limit_in_bytes), or 0.
double cgroupLimitBytes() {
  for (const char* p :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream f(p);
    std::string v;
    if (!(f >> v) || v == "max") continue;
    char* end = nullptr;
    const double b = std::strtod(v.c_str(), &end);
    // cgroup v1 reports "no limit" as a huge number (about 2^63).
    if (end != v.c_str() && b > 0 && b < 1e18) return b;
  }
  return 0;
}

}  // namespace

std::string megabytes(double mb) {
  char buf[64];
  std::snprintf(buf, sizeof buf, mb < 10 ? "%.1f MB" : "%.0f MB", mb);
  return buf;
}

double machineMemoryMb() {
  double total_kb = 0;
  std::ifstream f("/proc/meminfo");
  std::string key;
  while (f >> key) {
    if (key == "MemTotal:") {
      f >> total_kb;
      break;
    }
    std::getline(f, key);
  }
  double mb = total_kb / 1024.0;
  const double cg = cgroupLimitBytes() / (1024.0 * 1024.0);
  if (cg > 0 && (mb <= 0 || cg < mb)) mb = cg;
  return mb > 0 ? mb : 4096.0;  // unknown: assume a small machine
}

RunLimits loadRunLimits(Config& cfg) {
  RunLimits l;
  l.max_range_m = cfg.getDouble("limits", "max_range_m", l.max_range_m, 0.01, 1e5);
  l.max_odometry_jump_m =
      cfg.getDouble("limits", "max_odometry_jump_m", l.max_odometry_jump_m, 0, 1e7);
  l.max_map_cells = cfg.getInt("limits", "max_map_cells", l.max_map_cells, 1, int64_t{1} << 31);
  l.max_memory_mb = cfg.getDouble("limits", "max_memory_mb", 0, 0, 1e9);
  if (l.max_memory_mb == 0) l.max_memory_mb = 0.8 * machineMemoryMb();
  return l;
}

void checkOdometryJumps(const Log& log, const RunLimits& limits) {
  for (std::size_t t = 0; t < log.steps.size(); ++t) {
    const LogStep& s = log.steps[t];
    if (!s.odometry.isFinite() || !std::isfinite(s.timestamp_s))
      throw UserError(log.path + ": step " + std::to_string(t) +
                      ": odometry or timestamp is not finite");
    if (t == 0 || limits.max_odometry_jump_m <= 0) continue;
    const dpmap::Pose2& a = log.steps[t - 1].odometry;
    const double jump = std::hypot(s.odometry.x_m - a.x_m, s.odometry.y_m - a.y_m);
    if (jump > limits.max_odometry_jump_m)
      throw UserError(log.path + ": step " + std::to_string(t) + " (t = " +
                      Json::number(s.timestamp_s) + " s): the odometry jumps " + metres(jump) +
                      " from the previous step, more than [limits] max_odometry_jump_m = " +
                      metres(limits.max_odometry_jump_m) +
                      " (a teleport or a corrupt reading; raise the limit if it is real)");
  }
}

void checkFilterMemory(const dpmap::FilterOptions& filter, const RunLimits& limits,
                       const std::string& where_particles) {
  // Per proposal: pose, two weights, an ancestor index; per particle: two Particle records
  // and up to two tree nodes. A lower bound of what the filter allocates before any map.
  const double n = static_cast<double>(filter.particles);
  const double bytes =
      n * static_cast<double>(filter.proposals_per_particle) * 48.0 + n * (2 * 40.0 + 2 * 128.0);
  const double mb = bytes / (1024.0 * 1024.0);
  if (mb > limits.max_memory_mb)
    throw UserError(where_particles + ": " + std::to_string(filter.particles) + " particles x " +
                    std::to_string(filter.proposals_per_particle) + " proposals need at least " +
                    Json::number(std::round(mb)) + " MB, more than [limits] max_memory_mb = " +
                    Json::number(std::round(limits.max_memory_mb)) + " MB");
}

int64_t MapBounds::Box::cells() const {
  if (empty()) return 0;
  const double w = static_cast<double>(x1) - static_cast<double>(x0) + 1;
  const double h = static_cast<double>(y1) - static_cast<double>(y0) + 1;
  const double c = w * h;
  return c >= 9e18 ? std::numeric_limits<int64_t>::max() : static_cast<int64_t>(c);
}

std::string MapBounds::describe(const Box& b) const {
  if (b.empty()) return "0 cells";
  const int64_t w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%lld x %lld cells (%.6g x %.6g m)", static_cast<long long>(w),
                static_cast<long long>(h), static_cast<double>(w) * res_,
                static_cast<double>(h) * res_);
  return buf;
}

std::string MapBounds::checkStep(const std::vector<dpmap::Particle>& particles,
                                 const dpmap::Pose2& odometry, double reach_m) const {
  double x0 = HUGE_VAL, y0 = HUGE_VAL, x1 = -HUGE_VAL, y1 = -HUGE_VAL;
  for (const dpmap::Particle& p : particles) {
    const dpmap::Pose2 q = p.pose.compose(odometry);
    x0 = std::min(x0, q.x_m);
    y0 = std::min(y0, q.y_m);
    x1 = std::max(x1, q.x_m);
    y1 = std::max(y1, q.y_m);
  }
  if (particles.empty()) return {};
  if (!(std::isfinite(x0) && std::isfinite(y0) && std::isfinite(x1) && std::isfinite(y1)))
    return "a particle's pose is not finite";
  // Cell indices in double first: a pose far enough away is outside the grid's int32 range.
  const double lim = 2147483000.0;
  const double cx0 = std::floor((x0 - reach_m) / res_), cy0 = std::floor((y0 - reach_m) / res_);
  const double cx1 = std::floor((x1 + reach_m) / res_), cy1 = std::floor((y1 + reach_m) / res_);
  if (!(cx0 > -lim && cy0 > -lim && cx1 < lim && cy1 < lim))
    return "the particles would be at x " + metres(x0) + " .. " + metres(x1) + ", y " + metres(y0) +
           " .. " + metres(y1) + ", outside the map's coordinate range at this resolution";
  Box next = box();
  next.add(static_cast<int64_t>(cx0), static_cast<int64_t>(cy0));
  next.add(static_cast<int64_t>(cx1), static_cast<int64_t>(cy1));
  if (next.cells() > max_cells_)
    return "the map would grow to " + describe(next) +
           ", more than [limits] max_map_cells = " + std::to_string(max_cells_) +
           " (particles at x " + metres(x0) + " .. " + metres(x1) + ", y " + metres(y0) + " .. " +
           metres(y1) + ", sensor reach " + metres(reach_m) + ")";
  return {};
}

void MapBounds::beginStep(double reach_m) {
  std::lock_guard<std::mutex> lock(mutex_);
  step_reach_m_ = reach_m;
  step_box_ = Box{};
}

std::string MapBounds::propose(const dpmap::Pose2& pose) {
  if (!pose.isFinite()) return {};
  // Cell indices in double first, as in checkStep.
  const double lim = 2147483000.0;
  std::lock_guard<std::mutex> lock(mutex_);
  const double r = step_reach_m_;
  const double cx0 = std::floor((pose.x_m - r) / res_), cy0 = std::floor((pose.y_m - r) / res_);
  const double cx1 = std::floor((pose.x_m + r) / res_), cy1 = std::floor((pose.y_m + r) / res_);
  if (!(cx0 > -lim && cy0 > -lim && cx1 < lim && cy1 < lim))
    return "a particle would be at x " + metres(pose.x_m) + ", y " + metres(pose.y_m) +
           ", outside the map's coordinate range at this resolution";
  Box step = step_box_;
  step.add(static_cast<int64_t>(cx0), static_cast<int64_t>(cy0));
  step.add(static_cast<int64_t>(cx1), static_cast<int64_t>(cy1));
  Box all = box_;
  all.add(step);
  if (all.cells() > max_cells_)
    return "the motion model's proposals (odometry and its noise) would grow the map to " +
           describe(all) + ", more than [limits] max_map_cells = " + std::to_string(max_cells_) +
           " (a particle at x " + metres(pose.x_m) + ", y " + metres(pose.y_m) + ", sensor reach " +
           metres(r) + ")";
  step_box_ = step;
  return {};
}

void MapBounds::include(const Box& written) {
  std::lock_guard<std::mutex> lock(mutex_);
  Box next = box_;
  next.add(written);
  if (next.cells() > max_cells_)
    throw UserError("the map would grow to " + describe(next) +
                    ", more than [limits] max_map_cells = " + std::to_string(max_cells_));
  box_ = next;
}

MapBounds::Box MapBounds::box() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return box_;
}

double exportMemoryMb(const MapBounds& bounds, double export_resolution_m) {
  const double res = bounds.resolution();
  const double factor =
      export_resolution_m > res ? std::max(1.0, std::round(export_resolution_m / res)) : 1.0;
  const double cells = static_cast<double>(bounds.box().cells()) / (factor * factor);
  // Plus what the writers' libraries (OpenCV, MRPT, OctoMap, zlib) take whatever the map's
  // size: 9-10 MB measured on the track at 5 cm and at 1 cm.
  return 12.0 + cells * 16.0 / (1024.0 * 1024.0);
}

std::string exportMemoryProblem(const MapBounds& bounds, double export_resolution_m,
                                const RunLimits& limits, double rss_mb) {
  const double mb = exportMemoryMb(bounds, export_resolution_m);
  if (rss_mb + mb <= limits.max_memory_mb) return {};
  return "the map export (" + bounds.describe(bounds.box()) + ") needs about " + megabytes(mb) +
         " more than the " + megabytes(rss_mb) +
         " in use, over [limits] max_memory_mb = " + megabytes(limits.max_memory_mb) +
         ": set [output] export_resolution_m larger";
}

std::string octomapMemoryProblem(std::size_t occupied_cells, double resolution_m, double height_m,
                                 const RunLimits& limits, double rss_mb) {
  const double layers = std::max(1.0, std::ceil(height_m / resolution_m - 1e-9));
  const double voxels = static_cast<double>(occupied_cells) * layers;
  const double mb = voxels * 50.0 / (1024.0 * 1024.0);
  if (rss_mb + mb <= limits.max_memory_mb) return {};
  return Json::number(voxels) + " voxels (" + std::to_string(occupied_cells) +
         " occupied cells x " + Json::number(layers) + " layers) may need " + megabytes(mb) +
         " more than the " + megabytes(rss_mb) +
         " in use, over [limits] max_memory_mb = " + megabytes(limits.max_memory_mb) +
         ": lower [output] octomap_height_m or raise [output] export_resolution_m";
}

double scanReach(const models::RangeScanData& scan, double no_return_trace_m) {
  double offset = 0, reading = 0;
  for (const models::RangeBeam& b : scan.beams) {
    offset = std::max(offset, std::hypot(b.origin.x_m, b.origin.y_m));
    const double r = b.no_return ? std::min(scan.max_range_m, no_return_trace_m) : b.range_m;
    if (std::isfinite(r)) reading = std::max(reading, r);
  }
  return offset + reading + 1.0;
}

}  // namespace dpslam
