#pragma once
/// The bounds `dpslam run` keeps to, so that an absurd input (a billion-metre reading, a robot
/// that teleports kilometres, a map larger than the machine's memory) is refused with a clear
/// message, or handled within the configured bounds, instead of hanging or being killed for
/// lack of memory. Configured in the [limits] section (config/default.ini documents the keys).

#include "app/Config.h"
#include "app/Log.h"
#include "dpmap/Models.h"
#include "dpmap/ParticleFilter.h"
#include "models/SensorModels.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace dpslam {

struct RunLimits {
  /// Readings beyond this range (m) are treated as "no return" (counted in summary.json),
  /// whatever maximum range the log declares: a ray is never traced further.
  double max_range_m = 200;
  /// An odometry change between two consecutive steps longer than this (m) is refused as a
  /// teleport before the run starts (0: not checked).
  double max_odometry_jump_m = 100;
  /// The map's bounding box may cover at most this many cells (map resolution). A step that
  /// would grow it further stops the run, keeping what was completed.
  int64_t max_map_cells = 100'000'000;
  /// Resident memory (MB): the run stops (keeping what was completed) before a step that would
  /// leave no room under it for one more step and the map export (exportMemoryMb); from the
  /// config, 0 means 80 % of the machine's memory (or of the cgroup's limit).
  double max_memory_mb = 0;
};

/// Reads [limits] (keys max_range_m, max_odometry_jump_m, max_map_cells, max_memory_mb) and
/// resolves max_memory_mb = 0 to the machine's bound. Errors name the key.
RunLimits loadRunLimits(Config& cfg);

/// Physical memory available to this process (MB): the smaller of MemTotal and the cgroup's
/// memory limit, if any.
double machineMemoryMb();

/// "3.2 MB" / "120 MB" (one decimal below 10 MB), for messages about memory.
std::string megabytes(double mb);

/// Refuses (UserError naming the log, the step, its timestamp and the key) a log whose
/// odometry jumps by more than limits.max_odometry_jump_m between consecutive steps, or that
/// holds a non-finite odometry reading.
void checkOdometryJumps(const Log& log, const RunLimits& limits);

/// Refuses (UserError naming the key) a filter whose particle arrays alone would exceed the
/// memory limit.
void checkFilterMemory(const dpmap::FilterOptions& filter, const RunLimits& limits,
                       const std::string& where_particles);

/// The bounding box, in cells, of everything the filter wrote, kept below max_map_cells.
/// Shared by the sensor model wrapper (which sees every cell written) and the check before
/// each step. Thread-safe.
class MapBounds {
 public:
  MapBounds(int64_t max_cells, double resolution_m) : max_cells_(max_cells), res_(resolution_m) {}

  struct Box {
    int64_t x0 = std::numeric_limits<int64_t>::max(), y0 = std::numeric_limits<int64_t>::max();
    int64_t x1 = std::numeric_limits<int64_t>::min(), y1 = std::numeric_limits<int64_t>::min();
    bool empty() const { return x0 > x1; }
    void add(int64_t x, int64_t y) {
      x0 = std::min(x0, x);
      y0 = std::min(y0, y);
      x1 = std::max(x1, x);
      y1 = std::max(y1, y);
    }
    void add(const Box& b) {
      if (b.empty()) return;
      add(b.x0, b.y0);
      add(b.x1, b.y1);
    }
    /// Cells covered (saturating; 0 if empty).
    int64_t cells() const;
  };

  /// Checks, before a step, that the particles moved by `odometry` and seeing `reach_m` around
  /// them keep the map within the limit. Returns an empty string if so, else why not.
  std::string checkStep(const std::vector<dpmap::Particle>& particles, const dpmap::Pose2& odometry,
                        double reach_m) const;
  /// Starts a step whose scan reaches `reach_m` around the robot: the step's proposals' box is
  /// emptied.
  void beginStep(double reach_m);
  /// Adds a pose the motion model proposed this step, widened by the step's reach, to the
  /// step's box. Returns an empty string if the map's box with the step's still fits the
  /// limit, else why not. A pose that is not finite is left to the filter to refuse.
  std::string propose(const dpmap::Pose2& pose);
  /// Records the cells of one insert, or throws UserError if they break the limit.
  void include(const Box& written);
  Box box() const;
  int64_t maxCells() const { return max_cells_; }
  double resolution() const { return res_; }
  /// "W x H cells (w x h m)" for messages.
  std::string describe(const Box& b) const;

 private:
  int64_t max_cells_;
  double res_;
  mutable std::mutex mutex_;
  Box box_;
  double step_reach_m_ = 0;
  Box step_box_;  // this step's proposals, widened by step_reach_m_
};

/// Thrown by a motion model to refuse a step before the filter has changed (the proposals are
/// all drawn before anything else: dpmap::ParticleFilter::processStep): the run stops before
/// that step, keeping the steps done, as when RunHooks::before_step gives a reason.
struct StepRefused : UserError {
  using UserError::UserError;
};

/// Wraps a motion model: every pose it samples goes through MapBounds::propose, and one that
/// would grow the map beyond max_map_cells (e.g. a teleport the motion noise spreads over
/// kilometres) throws StepRefused, so the map limit stops the run between two steps even when
/// the particles' noise-free poses, checked before the step, fitted.
class BoundedMotionModel final : public dpmap::MotionModel {
 public:
  BoundedMotionModel(const dpmap::MotionModel& inner, MapBounds& bounds)
      : inner_(inner), bounds_(bounds) {}
  dpmap::Pose2 sample(const dpmap::Pose2& from, const dpmap::Pose2& odometry,
                      dpmap::Rng& rng) const override {
    const dpmap::Pose2 p = inner_.sample(from, odometry, rng);
    const std::string why = bounds_.propose(p);
    if (!why.empty()) throw StepRefused(why);
    return p;
  }

 private:
  const dpmap::MotionModel& inner_;
  MapBounds& bounds_;
};

/// The memory (MB) the map exports' rasters need for the map of `bounds` exported at
/// `export_resolution_m`: about 16 bytes per exported cell (float grid, images, MRPT grid),
/// plus 12 MB for the writers' libraries and buffers.
double exportMemoryMb(const MapBounds& bounds, double export_resolution_m);

/// Why the map export would not fit in the memory left under the limit with `rss_mb` in use
/// (a message naming [output] export_resolution_m and [limits] max_memory_mb), or empty if it
/// fits.
std::string exportMemoryProblem(const MapBounds& bounds, double export_resolution_m,
                                const RunLimits& limits, double rss_mb);

/// Why an OctoMap export, whose voxels (occupied cells x height / resolution, about 50 bytes
/// each before pruning) would not fit in the memory left under the limit with `rss_mb` in use
/// (a message naming [output] octomap_height_m), or empty if it fits.
std::string octomapMemoryProblem(std::size_t occupied_cells, double resolution_m, double height_m,
                                 const RunLimits& limits, double rss_mb);

/// The farthest a sensor model can write from the robot with this scan (m): the sensors'
/// offsets plus the longest reading (no-return beams: min(max range, no_return_trace_m)),
/// plus one metre of margin.
double scanReach(const models::RangeScanData& scan, double no_return_trace_m);

/// Wraps a sensor model: weighting is unchanged; every cell written goes through MapBounds, so
/// the map can never outgrow max_map_cells even if the check before the step missed it.
template <class Cell>
class BoundedSensorModel final : public dpmap::SensorModel<Cell> {
 public:
  BoundedSensorModel(const dpmap::SensorModel<Cell>& inner, MapBounds& bounds)
      : inner_(inner), bounds_(bounds) {}
  /// The same, owning the model it wraps.
  BoundedSensorModel(std::unique_ptr<const dpmap::SensorModel<Cell>> inner, MapBounds& bounds)
      : owned_(std::move(inner)), inner_(*owned_), bounds_(bounds) {}
  double logLikelihood(const dpmap::Pose2& pose, const dpmap::MapView<Cell>& map) const override {
    return inner_.logLikelihood(pose, map);
  }
  double quickLogLikelihood(const dpmap::Pose2& pose,
                            const dpmap::MapView<Cell>& map) const override {
    return inner_.quickLogLikelihood(pose, map);
  }
  void insert(const dpmap::Pose2& pose, dpmap::MapUpdate<Cell>& map) const override {
    Update u(map, bounds_);
    inner_.insert(pose, u);
    bounds_.include(u.written);
  }
  /// The wrapper only passes cells through: deltas stay deltas (inserts may then run in
  /// parallel; MapBounds is thread-safe).
  bool insertsDeltas() const override { return inner_.insertsDeltas(); }

 private:
  struct Update final : dpmap::MapUpdate<Cell> {
    Update(dpmap::MapUpdate<Cell>& m, MapBounds& b) : inner(m), bounds(b), start(b.box()) {}
    Cell& cell(dpmap::CellIndex c, bool* was_unknown) override {
      if (written.empty() || c.x < written.x0 || c.x > written.x1 || c.y < written.y0 ||
          c.y > written.y1) {
        MapBounds::Box next = written;
        next.add(c.x, c.y);
        grow(next);
      }
      return inner.cell(c, was_unknown);
    }
    const Cell* before(dpmap::CellIndex c) const override { return inner.before(c); }
    void addDeltas(const dpmap::CellIndex* cells, const Cell* deltas, std::size_t n) override {
      if (n == 0) return;
      MapBounds::Box next = written;  // all of the cells at once, then one check
      for (std::size_t i = 0; i < n; ++i) next.add(cells[i].x, cells[i].y);
      grow(next);
      inner.addDeltas(cells, deltas, n);
    }
    /// The insert's box becomes `next`, or UserError if the map would outgrow the limit.
    void grow(const MapBounds::Box& next) {
      MapBounds::Box all = start;
      all.add(next);
      if (all.cells() > bounds.maxCells()) bounds.include(next);  // throws
      written = next;
    }
    dpmap::MapUpdate<Cell>& inner;
    MapBounds& bounds;
    const MapBounds::Box start;
    MapBounds::Box written;
  };
  std::unique_ptr<const dpmap::SensorModel<Cell>> owned_;  ///< empty unless constructed owning
  const dpmap::SensorModel<Cell>& inner_;
  MapBounds& bounds_;
};

}  // namespace dpslam
