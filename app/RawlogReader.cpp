#include "app/RawlogReader.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/MrptRead.h"
#include "app/MrptSandbox.h"

#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CObservationRange.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <sstream>
#include <vector>

namespace dpslam {
namespace {

dpmap::Pose2 toPose2(const mrpt::poses::CPose2D& p) {
  return {p.x(), p.y(), p.phi()};
}

class RawlogParser {
 public:
  RawlogParser(const std::string& path, const LogReadOptions& opt) : path_(path), opt_(opt) {}

  /// Called with the index of every entry before it is read.
  std::function<void(uint64_t)> on_entry;

  Log run() {
    InputFile in(path_);
    InputFileStream stream(in);
    auto archive = mrpt::serialization::archiveFrom(stream);
    Log log;
    log.path = path_;
    log.format = "rawlog";
    for (entry_ = 0;; ++entry_) {
      if (opt_.max_steps > 0 && steps_.size() >= opt_.max_steps) break;
      bool at_end = false;
      try {
        at_end = in.atEnd();
      } catch (const UserError& e) {
        fail(e.what());
      }
      if (at_end) break;
      mrpt::serialization::CSerializable::Ptr obj;
      if (on_entry) on_entry(entry_);
      const std::uint64_t at_byte = in.position();
      try {
        obj = archive.ReadObject();
      } catch (const std::exception& e) {
        if (!stream.error().empty()) fail(stream.error());
        bool eof = dynamic_cast<const mrpt::serialization::CExceptionEOF*>(&e) != nullptr;
        try {
          eof = eof || in.atEnd();
        } catch (const UserError& z) {
          fail(z.what());
        }
        // MRPT's text is not shown: it names MRPT's internals, not what is wrong with the file.
        const MrptReadError r = classifyMrptReadError(e, eof);
        const std::string where = "the object at byte " + std::to_string(at_byte) +
                                  (in.compressed() ? " of the decompressed data" : "");
        fail("cannot deserialise " + where + ": " + r.describe("rawlog"));
      }
      ++stats_.entries;
      handle(obj);
    }
    if (!have_odometry_)
      throw UserError(path_ +
                      ": no odometry (neither CActionRobotMovement2D nor "
                      "CObservationOdometry) in the rawlog");
    if (steps_.empty())
      throw UserError(path_ +
                      ": no range data (CObservation2DRangeScan or CObservationRange) "
                      "in the rawlog");
    log.steps = std::move(steps_);
    log.stats = stats_;
    return log;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    // Messages from InputFile already start with the path.
    std::string msg = what;
    if (msg.rfind(path_ + ": ", 0) == 0) msg = msg.substr(path_.size() + 2);
    throw UserError(path_ + ": entry " + std::to_string(entry_) + ": " + msg);
  }

  dpmap::Pose2 finitePose(const dpmap::Pose2& p, const char* what) const {
    if (!p.isFinite()) fail(std::string(what) + " holds a pose that is not finite");
    return p;
  }

  void handle(const mrpt::serialization::CSerializable::Ptr& obj) {
    using namespace mrpt::obs;
    if (auto acts = std::dynamic_pointer_cast<CActionCollection>(obj)) {
      last_obs_was_range_ = false;
      if (auto mv = acts->getActionByClass<CActionRobotMovement2D>()) {
        const mrpt::poses::CPose2D inc =
            mv->poseChange ? mv->poseChange->getMeanVal() : mv->rawOdometryIncrementReading;
        odometry_ = odometry_.compose(finitePose(toPose2(inc), "CActionRobotMovement2D"));
        have_odometry_ = true;
      }
      // Other action kinds (e.g. 3D movements) carry no planar odometry: skipped.
      const std::size_t others =
          acts->size() - (acts->getActionByClass<CActionRobotMovement2D>() ? 1 : 0);
      stats_.skipped_entries += others;
    } else if (auto sf = std::dynamic_pointer_cast<CSensoryFrame>(obj)) {
      last_obs_was_range_ = false;
      LogStep step;
      bool has_time = false;
      for (const CObservation::Ptr& o : *sf) {
        if (!o) continue;
        if (auto odo = std::dynamic_pointer_cast<CObservationOdometry>(o)) {
          odometry_ = finitePose(toPose2(odo->odometry), "CObservationOdometry");
          have_odometry_ = true;
        } else if (addRange(*o, step)) {
          if (!has_time) step.timestamp_s = mrpt::Clock::toDouble(o->timestamp);
          has_time = true;
        } else {
          ++stats_.skipped_entries;
        }
      }
      if (step.has_laser || step.has_sonar) {
        step.odometry = odometry_;
        steps_.push_back(std::move(step));
        logio::checkMemory(path_, steps_.size(), opt_);
      } else {
        ++stats_.empty_frames;  // its odometry increment is already folded into odometry_
      }
    } else if (auto o = std::dynamic_pointer_cast<CObservation>(obj)) {
      // Observation-only layout.
      if (auto odo = std::dynamic_pointer_cast<CObservationOdometry>(o)) {
        odometry_ = finitePose(toPose2(odo->odometry), "CObservationOdometry");
        have_odometry_ = true;
        last_obs_was_range_ = false;
        return;
      }
      const bool is_laser = IS_CLASS(*o, CObservation2DRangeScan);
      const bool is_sonar = IS_CLASS(*o, CObservationRange);
      if (!is_laser && !is_sonar) {
        ++stats_.skipped_entries;
        return;
      }
      if (!have_odometry_) {  // a range reading before any odometry cannot be placed
        ++stats_.skipped_entries;
        return;
      }
      const double t = mrpt::Clock::toDouble(o->timestamp);
      // A laser and a sonar reading of the same instant, with no odometry between, form one
      // step, as they would in a sensory frame.
      if (last_obs_was_range_ && !steps_.empty() && steps_.back().timestamp_s == t &&
          ((is_laser && !steps_.back().has_laser) || (is_sonar && !steps_.back().has_sonar))) {
        addRange(*o, steps_.back());
        return;
      }
      LogStep step;
      if (!addRange(*o, step)) {  // e.g. an empty scan
        ++stats_.skipped_entries;
        return;
      }
      step.timestamp_s = t;
      step.odometry = odometry_;
      steps_.push_back(std::move(step));
      logio::checkMemory(path_, steps_.size(), opt_);
      last_obs_was_range_ = true;
    } else {
      ++stats_.skipped_entries;
    }
  }

  /// Adds a laser or sonar observation to `step`. False if `o` is not range data the step can
  /// take (other class, a second laser, an empty scan).
  bool addRange(const mrpt::obs::CObservation& o, LogStep& step) {
    using namespace mrpt::obs;
    if (const auto* scan = dynamic_cast<const CObservation2DRangeScan*>(&o)) {
      if (step.has_laser || scan->getScanSize() == 0) return false;
      convertLaser(*scan, step.laser);
      step.has_laser = true;
      return true;
    }
    if (const auto* range = dynamic_cast<const CObservationRange*>(&o)) {
      if (range->sensedData.empty()) return false;
      convertSonar(*range, step.sonar, !step.has_sonar);
      step.has_sonar = true;
      return true;
    }
    return false;
  }

  void convertLaser(const mrpt::obs::CObservation2DRangeScan& in, LaserScan& out) {
    const std::size_t n = in.getScanSize();
    const double aperture = static_cast<double>(in.aperture);
    if (!std::isfinite(aperture) || aperture < 0)
      fail("CObservation2DRangeScan has an invalid aperture");
    out.max_range_m =
        opt_.laser_max_range_m > 0 ? opt_.laser_max_range_m : static_cast<double>(in.maxRange);
    const mrpt::poses::CPose3D& sp = in.sensorPose;
    out.sensor_pose = finitePose({sp.x(), sp.y(), sp.yaw()}, "CObservation2DRangeScan sensorPose");
    if (!(out.max_range_m > 0) || !std::isfinite(out.max_range_m))
      fail("CObservation2DRangeScan maxRange is not a positive number");
    // MRPT: beam i at -aperture/2 + i*aperture/(n-1) when rightToLeft, mirrored otherwise.
    // Ours always ascend in angle, so a left-to-right scan is stored reversed.
    out.angle_step_rad = n > 1 ? aperture / static_cast<double>(n - 1) : 0.0;
    out.angle_min_rad = n > 1 ? -aperture / 2 : 0.0;
    out.ranges_m.resize(n);
    out.valid.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t src = in.rightToLeft ? i : n - 1 - i;
      const float r = in.getScanRange(src);
      const bool flagged = in.getScanRangeValidity(src);
      if (flagged && (!std::isfinite(r) || r < 0))
        fail("CObservation2DRangeScan reading " + std::to_string(src) +
             " is negative or not finite but marked valid");
      const bool ok = flagged && r > 0 && static_cast<double>(r) < out.max_range_m;
      // An invalid reading keeps no value the filter could use: a non-finite or negative one
      // becomes the maximum range (it is "no return" anyway).
      out.ranges_m[i] = std::isfinite(r) && r >= 0 ? r : static_cast<float>(out.max_range_m);
      out.valid[i] = ok;
      if (!ok) ++stats_.max_range_readings;
    }
  }

  void convertSonar(const mrpt::obs::CObservationRange& in, SonarScan& out, bool first) {
    const double max_range = opt_.sonar_max_range_m > 0 ? opt_.sonar_max_range_m
                                                        : static_cast<double>(in.maxSensorDistance);
    if (first) {
      out.max_range_m = max_range;
      out.min_range_m = static_cast<double>(in.minSensorDistance);
      out.cone_aperture_rad = static_cast<double>(in.sensorConeApperture);
      if (!(out.max_range_m > 0) || !std::isfinite(out.max_range_m))
        fail("CObservationRange maxSensorDistance is not a positive number");
      if (!(out.min_range_m >= 0) || !std::isfinite(out.min_range_m))
        fail("CObservationRange minSensorDistance is negative or not finite");
      if (!(out.cone_aperture_rad >= 0) || !std::isfinite(out.cone_aperture_rad))
        fail("CObservationRange sensorConeApperture is negative or not finite");
    }
    for (const auto& m : in.sensedData) {
      const double d = static_cast<double>(m.sensedDistance);
      if (!std::isfinite(d) || d < 0)
        fail("CObservationRange reading of sensor " + std::to_string(m.sensorID) +
             " is negative or not finite");
      SonarBeam b;
      b.sensor_pose = finitePose({m.sensorPose.x, m.sensorPose.y, m.sensorPose.yaw},
                                 "CObservationRange sensorPose");
      b.range_m = d;
      // MRPT: 0 = no echo; the thesis: at or beyond the maximum range = no echo.
      b.no_return = d == 0 || d >= max_range;
      if (b.no_return) ++stats_.max_range_readings;
      out.beams.push_back(b);
    }
  }

  const std::string& path_;
  const LogReadOptions& opt_;
  std::size_t entry_ = 0;
  LogReadStats stats_;
  std::vector<LogStep> steps_;
  dpmap::Pose2 odometry_;
  bool have_odometry_ = false;
  bool last_obs_was_range_ = false;
};

/// The sandbox of rawlog reading: a child that reads a file as readRawlog would, under the
/// memory budget of an MRPT read (MrptSandbox.h), at most the request's limit.
Sandbox& rawlogSandbox() {
  static Sandbox sandbox(
      [](const std::string& request, const std::function<void(uint64_t)>& report) {
        // request: "max_steps laser_max sonar_max max_memory_mb\npath"
        LogReadOptions o;
        std::istringstream in(request);
        in >> o.max_steps >> o.laser_max_range_m >> o.sonar_max_range_m >> o.max_memory_mb;
        std::string path;
        in.get();
        std::getline(in, path);
        o.isolate_rawlog = false;
        // The run's own memory limit caps the budget; one lower than any small rawlog needs is
        // the run's to report, with its key, at step 0.
        limitMemoryToReadMrptFile(path, o.max_memory_mb);
        RawlogParser p(path, o);
        p.on_entry = report;
        p.run();
      });
  return sandbox;
}

}  // namespace

Log readRawlog(const std::string& path, const LogReadOptions& options) {
  if (options.isolate_rawlog) {
    // First read the file in the sandbox (see Sandbox.h): if MRPT's deserialiser blows up on
    // it, only the child dies.
    const double timeout_s = mrptReadTimeoutS(path);
    char head[160];
    std::snprintf(head, sizeof head, "%zu %.17g %.17g %.17g\n", options.max_steps,
                  options.laser_max_range_m, options.sonar_max_range_m, options.max_memory_mb);
    const SandboxOutcome r = rawlogSandbox().run(head + path, 0, timeout_s);
    throwIfMrptReadFailed(r, path + ": entry " + std::to_string(r.progress) + ": ", "rawlog",
                          timeout_s);
  }
  return RawlogParser(path, options).run();
}

}  // namespace dpslam
