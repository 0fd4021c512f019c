// Fuzz targets of the text inputs of `dpslam eval` and of the trajectories dpslam writes: TUM
// trajectories (both readers) and Freiburg relations files.

#include "app/EvalIO.h"
#include "app/Relations.h"
#include "app/TrajectoryIO.h"
#include "tests/fuzz/FuzzSupport.h"
#include "tests/fuzz/FuzzTargets.h"

#include <cmath>

namespace dpslam::fuzz {
namespace {

bool close(double a, double b) {
  return std::abs(a - b) <= 1e-9 + 1e-12 * std::max(std::abs(a), std::abs(b));
}

double angleDiff(double a, double b) {
  return std::abs(dpmap::wrapAngle(a - b));
}

void checkPoses(const char* t, const std::vector<StampedPose>& poses) {
  for (const StampedPose& p : poses) {
    check(std::isfinite(p.t_s), t, "timestamp not finite");
    check(p.pose.isFinite(), t, "pose not finite");
  }
}

/// dpslam writes trajectories with formatTum: what it writes must read back as the same poses.
void checkRoundTrip(const char* t, const std::vector<StampedPose>& poses) {
  const std::string text = formatTum(poses);
  const std::string& path = inputAsFile(reinterpret_cast<const uint8_t*>(text.data()), text.size());
  std::vector<StampedPose> back;
  try {
    back = readTum(path);
  } catch (const UserError& e) {
    fail(t, std::string("formatTum wrote a trajectory readTum rejects: ") + e.what());
  }
  check(back.size() == poses.size(), t, "formatTum/readTum changed the number of poses");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    check(back[i].t_s == poses[i].t_s, t, "formatTum/readTum changed a timestamp");
    check(close(back[i].pose.x_m, poses[i].pose.x_m) && close(back[i].pose.y_m, poses[i].pose.y_m),
          t, "formatTum/readTum changed a position");
    check(angleDiff(back[i].pose.theta_rad, poses[i].pose.theta_rad) < 1e-9, t,
          "formatTum/readTum changed a heading");
  }
}

}  // namespace

void tum(const uint8_t* data, std::size_t size) {
  const std::string& path = inputAsFile(data, size);
  std::vector<StampedPose> a, b;
  bool a_ok = false, b_ok = false;
  try {
    a = readTum(path);  // dpslam's own reader (tests, eval of its outputs)
    checkPoses("tum", a);
    a_ok = true;
  } catch (const UserError& e) {
    checkUserError("tum", e, path);
  }
  try {
    b = readTumTrajectory(path);  // dpslam eval --traj / --gt
    checkPoses("tum", b);
    check(!b.empty(), "tum", "readTumTrajectory returned no pose");
    for (std::size_t i = 1; i < b.size(); ++i)
      check(b[i].t_s > b[i - 1].t_s, "tum", "readTumTrajectory: timestamps do not increase");
    b_ok = true;
  } catch (const UserError& e) {
    checkUserError("tum", e, path);
  }
  if (a_ok) checkRoundTrip("tum", a);
  if (b_ok) checkRoundTrip("tum", b);
}

void relations(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const std::vector<Relation> r = parseRelations(text, "fuzz.relations");
    check(!r.empty(), "relations", "no relation returned");
    for (std::size_t i = 0; i < r.size(); ++i) {
      check(std::isfinite(r[i].t1_s) && std::isfinite(r[i].t2_s) && r[i].pose.isFinite(),
            "relations", "relation not finite");
      check(i == 0 || r[i].line > r[i - 1].line, "relations", "line numbers do not increase");
    }
  } catch (const UserError& e) {
    checkUserError("relations", e, "fuzz.relations");
  }
}

}  // namespace dpslam::fuzz
