// The penetration model's quick score (pre-scoring): the same per-beam sum over a subset of
// the beams, and a ranking of poses that agrees with the full score on a real map.

#include "dpmap/DPMap.h"
#include "models/SensorModels.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dpslam::models {
namespace {

// A scan of 36 beams from the robot's centre in a square room, ranges to its walls.
RangeScanData roomScan(const dpmap::Pose2& pose, double half_side) {
  RangeScanData scan;
  scan.max_range_m = 10;
  for (int i = 0; i < 36; ++i) {
    const double a = -3.14159265358979 + i * 2 * 3.14159265358979 / 36;
    const double c = std::cos(pose.theta_rad + a), s = std::sin(pose.theta_rad + a);
    const double tx = c > 0   ? (half_side - pose.x_m) / c
                      : c < 0 ? (-half_side - pose.x_m) / c
                              : 1e9;
    const double ty = s > 0   ? (half_side - pose.y_m) / s
                      : s < 0 ? (-half_side - pose.y_m) / s
                              : 1e9;
    scan.beams.push_back({{0, 0, a}, std::min(tx, ty), false});
  }
  return scan;
}

TEST(PenetrationModel, QuickScoreSumsEveryNthOfTheBeamsUsed) {
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  const RangeScanData scan = roomScan({0, 0, 0}, 2.0);
  PenetrationOptions o;
  o.resolution_m = 0.05;
  o.sigma_m = 0.05;
  const PenetrationModel writer(o, scan);
  dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
  writer.insert({0, 0, 0}, update);
  map.prepareReads();
  const dpmap::NodeMapView<dpmap::PenetrationCell> view(map, root);
  const dpmap::Pose2 pose{0.03, -0.02, 0.01};

  PenetrationOptions a = o, b = o;
  a.beam_stride = 2;
  a.prescore_beam_stride = 3;
  b.beam_stride = 6;  // the beams a's quick score uses
  EXPECT_EQ(PenetrationModel(a, scan).quickLogLikelihood(pose, view),
            PenetrationModel(b, scan).logLikelihood(pose, view));
  a.prescore_beam_stride = 1;
  EXPECT_EQ(PenetrationModel(a, scan).quickLogLikelihood(pose, view),
            PenetrationModel(a, scan).logLikelihood(pose, view));
  a.prescore_beam_stride = 0;
  EXPECT_THROW(PenetrationModel(a, scan), dpmap::InvalidArgument);
}

TEST(PenetrationModel, QuickScoreRanksPosesLikeTheFullScore) {
  // Map the room from the centre, then score a scan taken 10 cm off-centre at poses around it.
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  PenetrationOptions o;
  o.resolution_m = 0.05;
  o.sigma_m = 0.05;
  o.prescore_beam_stride = 4;
  const RangeScanData first = roomScan({0, 0, 0}, 2.0);
  dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
  PenetrationModel(o, first).insert({0, 0, 0}, update);
  map.prepareReads();
  const dpmap::NodeMapView<dpmap::PenetrationCell> view(map, root);
  const dpmap::Pose2 truth{0.1, 0, 0};
  const RangeScanData second = roomScan(truth, 2.0);  // the model keeps a reference to it
  const PenetrationModel m(o, second);
  const double at_truth = m.quickLogLikelihood(truth, view);
  for (const dpmap::Pose2& off : {dpmap::Pose2{0.35, 0, 0}, dpmap::Pose2{-0.2, 0, 0},
                                  dpmap::Pose2{0.1, 0.3, 0}, dpmap::Pose2{0.1, 0, 0.3}}) {
    EXPECT_GT(at_truth, m.quickLogLikelihood(off, view)) << off.x_m << " " << off.y_m;
    EXPECT_GT(m.logLikelihood(truth, view), m.logLikelihood(off, view));
  }
}

}  // namespace
}  // namespace dpslam::models
