#pragma once
/// The parts of `dpslam run` around the filter loop: settings from the config, conversion of a
/// log step into the sensor models' scan, map export, progress display, memory readings.

#include "app/Config.h"
#include "app/Log.h"
#include "app/LogReader.h"
#include "app/MapWriters.h"
#include "app/RunLimits.h"
#include "app/ScanMatching.h"
#include "app/UpdateSteps.h"
#include "app/VirtualSonar.h"
#include "dpmap/DPMap.h"
#include "dpmap/ParticleFilter.h"
#include "models/PathLoopClosure.h"
#include "models/SensorModels.h"
#include "models/SonarConeModel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace dpslam {

/// [sensor] model: which sensor model weighs and writes the maps.
enum class SensorModelKind {
  kThesisBinary,  ///< thesis-binary: the thesis's eq. 16 on a binary map (sonar)
  kPenetration,   ///< penetration: DP-SLAM 2.0's penetration cells (laser, sonar)
  kSonarCone,     ///< sonar-cone: the nearest surface in a sonar's cone answers
};
/// The config's name of a sensor model, and back (throws dpmap::InvalidArgument if unknown).
const char* sensorModelName(SensorModelKind k);
SensorModelKind parseSensorModel(const std::string& name);

/// One map's sensor-model parameters ([sensor], or [high_sensor] for the high level). Each
/// model's defaults, its resolution's too, are its options struct's.
struct SensorSettings {
  double resolution_m = models::PenetrationOptions{}.resolution_m;
  models::ThesisBinaryOptions thesis;
  models::PenetrationOptions penetration;
  models::SonarConeOptions cone;
  /// The value of a setting for `model`, picked from the three models' values.
  template <class T>
  static T of(SensorModelKind model, T thesis_value, T penetration_value, T cone_value) {
    return model == SensorModelKind::kThesisBinary ? thesis_value
           : model == SensorModelKind::kSonarCone  ? cone_value
                                                   : penetration_value;
  }
  /// The selected model's default cell size.
  double defaultResolution(SensorModelKind model) const {
    return of(model, thesis.resolution_m, penetration.resolution_m, cone.resolution_m);
  }
};

struct RunSettings {
  // [input]
  std::string log_path;
  /// Where log_path was given, for errors about the file: "CONFIG [input] log" (Config::where),
  /// "--set input.log=... [input] log", "--log".
  std::string log_given_by;
  std::string format = "auto";
  std::size_t max_steps = 0;
  std::string sensor = "auto";  ///< sonar | laser | auto
  double laser_max_range_m = 0;
  double sonar_max_range_m = 0;
  bool scan_matching = false;  ///< [input] scan_matching = icp or mixture: a scan match runs
  /// [input] scan_matching = mixture: the wheel odometry stays the log's, and this share of the
  /// filter's proposals is drawn round the scan-matched increment instead (LogStep::
  /// matched_odometry); 0 with icp, where the scan match replaces the odometry.
  double scan_match_mixture = 0;
  ScanMatchOptions scan_match;
  VirtualSonarOptions virtual_sonar;  ///< [input] virtual_sonar*: sonar readings from the laser
  // [filter]
  dpmap::FilterOptions filter;
  uint64_t seed = 1;
  bool initial_pose_from_odometry = true;
  dpmap::Pose2 initial_pose;  ///< used when not from odometry ("zero" or "x y theta")
  std::string mode = "flat";  ///< [filter] mode: flat | hierarchical
  UpdateThresholds updates;   ///< [filter] update_min_travel_m, update_min_rotation_rad
  /// [filter] calibration_passes: runs over the log, each after the first on the odometry
  /// corrected by the systematic errors fitted to the previous run's path (1 = no fit)
  std::size_t calibration_passes = 1;
  /// [loop_closure]: the filter's path straightened by a pose graph over matched multiscans
  /// (models/PathLoopClosure.h), then the map written along it
  bool loop_closure = false;
  models::PathLoopClosureOptions loop_closure_opts;
  // [sensor]
  SensorModelKind sensor_model = SensorModelKind::kPenetration;
  SensorSettings sensor_opts;
  // [hierarchy] and [high_sensor]: the high level of hierarchical mode
  std::size_t segment_steps = 40;
  std::size_t scan_stride = 1;
  std::size_t seed_steps = 20;  ///< [hierarchy] seed_steps (0 = each segment from an empty map)
  double high_start_sigma_xy_m = 0.05;
  double high_start_sigma_theta_rad = 0.0175;
  dpmap::FilterOptions high_filter;
  SensorSettings high_sensor_opts;
  // [output]
  std::string out_dir = "out";
  double export_resolution_m = 0;  ///< 0: export at the map's resolution
  double octomap_height_m = 0.5;
  std::string progress = "auto";  ///< auto | bar | lines | off
  // [limits]
  RunLimits limits;
};

/// Reads one sensor section for `model`, every key defaulting to `defaults`.
SensorSettings loadSensorSettings(Config& cfg, const std::string& section, SensorModelKind model,
                                  const SensorSettings& defaults);

/// How to read the log of `s`: its [input] step count and range overrides, and the memory
/// limit of its [limits], for every command that reads it.
LogReadOptions logReadOptions(const RunSettings& s);

/// Reads only [input] into `s` (relative log paths are relative to the config's folder).
void loadInputSettings(Config& cfg, const std::string& config_path, RunSettings& s);
/// Checks that the log names a regular file that can be opened, before anything reads it or
/// runs on it. Throws UserError "CONFIG [input] log: PATH: no such file" (or what else is
/// wrong), naming where the path was given (RunSettings::log_given_by).
void requireLogFile(const RunSettings& s);
/// Reads `initial_pose` of `section` (odometry | zero | "x y theta") into `s`.
void loadInitialPose(Config& cfg, const std::string& section, RunSettings& s);

/// Reads [input], [filter], [sensor], [hierarchy], [high_sensor], [output] and [limits] (not
/// [motion]); errors name the key.
RunSettings loadRunSettings(Config& cfg, const std::string& config_path);
/// The config's name of a proposal selection ([filter] proposal_selection).
const char* selectionName(dpmap::FilterOptions::Selection s);

/// Everything `dpslam run` checks in a config before reading the log: the settings, the
/// motion model ([motion]), no unknown key, and that the settings build a filter and sensor
/// model (resolution, initial pose inside the grid's range, memory of the particle arrays).
/// Throws UserError naming file, section and key. The fuzz target of configs calls this too.
struct RunSetup {
  RunSettings settings;
  std::unique_ptr<dpmap::MotionModel> motion;
};
RunSetup validateRunConfig(Config& cfg, const std::string& config_path);

/// [input] virtual_sonar > 0: every laser scan of the log also gives its virtual sonar ring
/// (app/VirtualSonar.h). Throws UserError if the log has no laser scan.
void applyVirtualSonar(const RunSettings& s, Log& log);

/// Resolves sensor = auto from the log's content and checks the log has the chosen data and
/// that the sensor model fits it (thesis-binary needs sonar). Throws UserError.
void resolveSensor(RunSettings& s, const Log& log);

struct RunCounters {
  std::size_t beams = 0;
  std::size_t no_return_beams = 0;
  std::size_t resampled = 0;
  std::size_t beyond_range_limit = 0;  ///< readings beyond [limits] max_range_m: no return
};

/// The step's readings for the sensor model, in the robot frame. The maximum range is the
/// log's, capped at [limits] max_range_m; readings at or beyond it are "no return".
models::RangeScanData toScan(const LogStep& step, const RunSettings& s, RunCounters& counters);

/// A progress display on stderr: a bar with step count, rate and ETA on a terminal, plain
/// lines every 10 % otherwise.
class Progress {
 public:
  Progress(std::size_t total, const std::string& mode);
  void update(std::size_t done);
  void finish();
  /// The steps done at the last update (also with the display off).
  std::size_t done() const { return done_; }

 private:
  std::size_t total_;
  std::size_t done_ = 0;
  bool bar_ = false, off_ = false;
  std::size_t next_line_ = 0;
  std::chrono::steady_clock::time_point start_, last_;
};

/// Rasterises a DP map over the bounding box of the cells any node wrote. `value(c)` gives
/// P(occupied) of cell c in map resolution (< 0 unknown). With export_res > res, each export
/// cell takes the maximum over the map cells it covers (walls stay visible).
template <class Cell, class F>
GridExport exportGrid(const dpmap::DPMap<Cell>& map, double res, double export_res, F&& value) {
  GridExport g;
  int32_t x0 = INT32_MAX, y0 = INT32_MAX, x1 = INT32_MIN, y1 = INT32_MIN;
  map.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    x0 = std::min(x0, c.x);
    y0 = std::min(y0, c.y);
    x1 = std::max(x1, c.x);
    y1 = std::max(y1, c.y);
  });
  if (x0 > x1) {  // nothing written: a 1 x 1 unknown map
    x0 = x1 = y0 = y1 = 0;
  }
  const int factor =
      export_res > res ? std::max(1, static_cast<int>(std::lround(export_res / res))) : 1;
  g.resolution_m = res * factor;
  const int64_t w = (int64_t{x1} - x0) / factor + 1, h = (int64_t{y1} - y0) / factor + 1;
  if (w * h > (int64_t{1} << 31))
    throw UserError("map export would need " + std::to_string(w * h) +
                    " cells: set [output] export_resolution_m larger");
  g.width = static_cast<int>(w);
  g.height = static_cast<int>(h);
  g.origin_x_m = x0 * res;
  g.origin_y_m = y0 * res;
  g.p_occupied.assign(static_cast<std::size_t>(w * h), -1.0f);
  map.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const float v = value(c);
    if (v < 0) return;
    const std::size_t i = static_cast<std::size_t>((c.y - y0) / factor) * g.width +
                          static_cast<std::size_t>((c.x - x0) / factor);
    g.p_occupied[i] = std::max(g.p_occupied[i], v);
  });
  return g;
}

}  // namespace dpslam
