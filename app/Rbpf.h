#pragma once
/// MRPT's stock RBPF-SLAM (mrpt::slam::CMetricMapBuilderRBPF) fed from a dpslam::Log: the
/// settings of `dpslam rbpf`, the conversion of a log step into MRPT's action and sensory
/// frame, and the export of MRPT's grid. Nothing here needs mrpt-slam: the RBPF itself runs in
/// the helper program `dpslam-rbpf` (app/RbpfMrpt.h, app/RbpfCommand.cpp), so that `dpslam`
/// does not load mrpt-slam and the ~120 shared libraries it pulls in (about 30 MB of resident
/// memory in every run).
///
/// The RBPF itself is configured by MRPT's own loader from a standard `rbpf-slam` INI section
/// (by default [MappingApplication] and its [MappingApplication_*] map sections), so a user's
/// existing MRPT config can be pasted unchanged, or given as it is (a stock rbpf-slam INI is a
/// valid `dpslam rbpf` config). Unlike MRPT, a key MRPT does not read or a value it would
/// misread is an error naming the key (app/MrptConfigCheck.h).

#include "app/Config.h"
#include "app/Log.h"
#include "app/MapWriters.h"
#include "app/RunSupport.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CSensoryFrame.h>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace mrpt::maps {
class COccupancyGridMap2D;
class TSetOfMetricMapInitializers;
}  // namespace mrpt::maps

namespace dpslam {

/// (section, key) -> how errors name it ("FILE [section] key", "--set ... [section] key").
using MrptKeyNames = std::map<std::pair<std::string, std::string>, std::string>;

struct RbpfSettings {
  /// [input] (log, format, sensor, max_steps, ranges), initial pose, out_dir and progress.
  RunSettings run;
  uint64_t seed = 1;  ///< seeds MRPT's global random generator
  /// The MRPT rbpf-slam configuration: a file (empty: the config file itself) and its section.
  std::string mrpt_config_path;
  std::string mrpt_section = "MappingApplication";
  /// The INI text handed to MRPT's loader (the whole MRPT file, or this config's MRPT sections).
  std::string mrpt_ini_text;
  /// Names for the MRPT keys this config itself gives (its sections, --set), for errors.
  MrptKeyNames mrpt_key_names;
  /// The odometry model MRPT's actions carry (CActionRobotMovement2D::computeFromOdometry).
  std::string motion_section = "motion";
  std::string motion_model = "mrpt_gaussian";  ///< mrpt_gaussian | thrun
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions motion;
  /// One CObservationRange per sonar (the fair baseline, design notes §3); false hands MRPT the
  /// whole ring as one observation, which its grid inserts along the first sonar only.
  bool split_sonar = true;
};

/// The sections of `cfg` that belong to the MRPT rbpf-slam config named `section`: the section
/// itself and every "section_*" (MRPT's map initialisers read "<section>_occupancyGrid_00_...").
std::vector<std::string> mrptSections(const Config& cfg, const std::string& section);

/// INI text of the given sections of `cfg`, as MRPT's loader reads it.
std::string sectionsText(const Config& cfg, const std::vector<std::string>& sections);

/// Reads [input], [rbpf], [limits] and the motion section [rbpf] names (MRPT's default
/// odometry model when the config has neither), marks the MRPT sections as used (they go to
/// MRPT's loader) and checks that MRPT accepts them and that the particles' maps fit under
/// [limits] max_memory_mb. A stock MRPT rbpf-slam INI is a valid config: without [input] log,
/// its [MappingApplication] rawlog_file (relative to the INI's folder) names the log. Throws
/// UserError naming the file and key.
RbpfSettings loadRbpfSettings(Config& cfg, const std::string& config_path);

/// The sections of a `dpslam run` / `dpslam compare` config that `dpslam rbpf` leaves to them
/// ([filter], [sensor], [output], [groundtruth], [compare], ...): a compare config runs with
/// `dpslam rbpf` as it is. [filter] seed and initial_pose are MRPT's defaults, as in compare.
void ignoreSectionsNotForRbpf(Config& cfg);

/// The one-line message of an MRPT exception (its "Message:" line, without the trace).
std::string mrptErrorMessage(const std::exception& e);

/// What an MRPT rbpf-slam configuration asks for, known before MRPT runs.
struct MrptRbpfSummary {
  std::size_t particles = 0;  ///< PF_options.sampleSize
  double resolution_m = 0;    ///< of its first occupancy grid; 0 if it builds none
  int pf_algorithm = 0;       ///< PF_options.PF_algorithm (mrpt::bayes::CParticleFilter)
  /// What each particle's grids take at their initial size (bytes; each particle owns a copy).
  double map_bytes_per_particle = 0;
};

/// Reads `ini_text` [section] with MRPT's own loaders of the two parts of the RBPF options that
/// live outside mrpt-slam: the particle filter's options and the map initialisers (the same
/// calls CMetricMapBuilderRBPF::TConstructionOptions::loadFromConfigFile makes first), every
/// value checked (MrptCheckedConfig; `names` names the keys in errors). Throws UserError if the
/// section is missing, MRPT rejects it, a value is malformed or out of range (sampleSize < 1),
/// or rawlog_offset is not 0.
MrptRbpfSummary describeMrptRbpf(const std::string& ini_text, const std::string& section,
                                 const std::string& origin, const MrptKeyNames& names = {});

/// Refuses (UserError naming `where_particles` and [limits] max_memory_mb) a configuration
/// whose particles' maps alone would exceed the memory limit.
void checkRbpfMemory(const MrptRbpfSummary& mrpt, const RunLimits& limits,
                     const std::string& where_particles);

/// The resolution of the first occupancy grid the initialisers build, or 0.
double gridResolution(const mrpt::maps::TSetOfMetricMapInitializers& maps);

/// MRPT's observations of one log step, stamped `step.timestamp_s`:
///  - laser: one CObservation2DRangeScan (symmetric about the sensor axis; the sensor yaw
///    absorbs an asymmetric angle_min), invalid beams marked invalid;
///  - sonar with split: one CObservationRange per sonar that returned an echo (no-return
///    readings are left out: MRPT's grid does nothing with a 0 range on insertion, and its
///    likelihood field would take it for a point at the sensor);
///  - sonar without split: one CObservationRange holding all echoes.
mrpt::obs::CSensoryFrame toSensoryFrame(const LogStep& step, const std::string& sensor,
                                        bool split_sonar);

/// The action of one step: the odometry increment `u` (robot frame) with MRPT's motion model.
mrpt::obs::CActionCollection toActions(const dpmap::Pose2& u, double timestamp_s,
                                       const RbpfSettings& s);

/// MRPT's grid as a GridExport (cells hold P(free) in MRPT; 0.5 exactly = never observed).
GridExport exportMrptGrid(const mrpt::maps::COccupancyGridMap2D& grid);

}  // namespace dpslam
