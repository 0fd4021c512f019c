// Hierarchical DP-SLAM pieces: composing a segment path onto a high-level pose, summarising a
// low-level filter, and the high level's proposal, weighting and map update.

#include "dpmap/Hierarchy.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dpmap {
namespace {

constexpr double kPi = 3.14159265358979323846;

void expectPose(const Pose2& p, double x, double y, double th) {
  EXPECT_NEAR(p.x_m, x, 1e-12);
  EXPECT_NEAR(p.y_m, y, 1e-12);
  EXPECT_NEAR(wrapAngle(p.theta_rad - th), 0, 1e-12);
}

TEST(Hierarchy, ComposeSegmentPlacesThePathAtTheHighLevelPose) {
  // Worked by hand: start at (1, 2) facing +y. One metre ahead is (1, 3); then one metre
  // left of that (in the segment frame: (1, 1), turned +90 deg) is (0, 3) facing -x.
  SegmentPath path;
  path.poses = {{1, 0, 0}, {1, 1, kPi / 2}};
  const auto g = composeSegment({1, 2, kPi / 2}, path);
  ASSERT_EQ(g.size(), 2u);
  expectPose(g[0], 1, 3, kPi / 2);
  expectPose(g[1], 0, 3, kPi);
}

// Exact odometry: the path of every particle is the integrated odometry.
class ExactMotion : public MotionModel {
 public:
  Pose2 sample(const Pose2& from, const Pose2& u, Rng&) const override { return from.compose(u); }
};

// Marks the cell under the robot (1 m cells) and scores -|y| of the pose.
class FloorSensor : public SensorModel<BinaryCell> {
 public:
  double logLikelihood(const Pose2& pose, const MapView<BinaryCell>& map) const override {
    const BinaryCell* c = map.read(cell(pose));
    return -std::abs(pose.y_m) + (c && c->occupied() ? 0.5 : 0.0);
  }
  void insert(const Pose2& pose, MapUpdate<BinaryCell>& map) const override {
    map.cell(cell(pose)).state = BinaryCell::kOccupied;
  }
  static CellIndex cell(const Pose2& p) {
    return {static_cast<int32_t>(std::floor(p.x_m)), static_cast<int32_t>(std::floor(p.y_m))};
  }
};

TEST(Hierarchy, SummaryHoldsEachParticlesPathOverTheSegment) {
  FilterOptions opt;
  opt.particles = 4;
  ParticleFilter<BinaryCell> low(opt, {0, 0, 0});
  ExactMotion motion;
  FloorSensor sensor;
  Rng rng(5);
  const Pose2 u{1, 0, kPi / 2};  // one metre, then a quarter turn: a unit square
  for (int i = 0; i < 3; ++i) low.processStep(u, motion, sensor, rng);
  const SegmentSummary s = summarizeSegment(low, 3);
  ASSERT_EQ(s.paths.size(), 4u);
  EXPECT_EQ(s.steps(), 3u);
  for (const auto& p : s.paths) {
    expectPose(p.poses[0], 1, 0, kPi / 2);
    expectPose(p.poses[1], 1, 1, kPi);
    expectPose(p.poses[2], 0, 1, -kPi / 2);
    EXPECT_NEAR(p.log_weight, std::log(0.25), 1e-9);  // all identical: uniform weights
  }
  // The last two generations only; asking for more than ran is an error.
  EXPECT_EQ(summarizeSegment(low, 2).paths[0].poses.size(), 2u);
  expectPose(summarizeSegment(low, 2).paths[0].poses[0], 1, 1, kPi);
  EXPECT_THROW(summarizeSegment(low, 4), InvalidArgument);
}

// Two paths over a 2-step segment, both ending 2 m ahead, equally weighted; path 1 wanders to
// y = 3 on the way.
SegmentSummary twoPaths() {
  SegmentSummary seg;
  seg.paths.resize(2);
  seg.paths[0].poses = {{1, 0, 0}, {2, 0, 0}};
  seg.paths[1].poses = {{1, 3, 0}, {2, 0, 0}};
  seg.paths[0].log_weight = seg.paths[1].log_weight = std::log(0.5);
  return seg;
}

TEST(Hierarchy, HighLevelDrawsPathsByWeightScoresAndInsertsAlongThem) {
  // Two paths over a 2-step segment, both ending 2 m ahead; path 1 wanders to y = 3 on the
  // way. With equal low-level weights, the -|y| score makes path 0 win; the map of the best
  // particle then holds the cells of path 0's global poses.
  SegmentSummary seg = twoPaths();
  FloorSensor sensor;
  const std::vector<const SensorModel<BinaryCell>*> scans{&sensor, &sensor};
  FilterOptions opt;
  opt.particles = 64;
  opt.resample_ess_fraction = 1.0;
  HighLevelFilter<BinaryCell> high(opt, {10, 0.5, 0});
  Rng rng(11);
  const StepStats st = high.processSegment(seg, scans, 1, rng);
  EXPECT_TRUE(st.resampled);
  const auto& pf = high.filter();
  // Every particle ends at start ⊕ (2, 0, 0); path 1's weight is e^-3 of path 0's, so almost
  // all survivors drew path 0, and the best one did.
  std::size_t tag0 = 0;
  for (std::size_t i = 0; i < pf.particles().size(); ++i) {
    expectPose(pf.particles()[i].pose, 12, 0.5, 0);
    tag0 += pf.path(i).back().tag == 0;
  }
  EXPECT_GT(tag0, 48u);
  const std::size_t best = pf.bestParticle();
  EXPECT_EQ(pf.path(best).back().tag, 0u);
  const NodeId node = pf.particles()[best].node;
  ASSERT_NE(pf.map().read(node, {11, 0}), nullptr);  // (11, 0.5) and (12, 0.5)
  ASSERT_NE(pf.map().read(node, {12, 0}), nullptr);
  EXPECT_EQ(pf.map().read(node, {11, 3}), nullptr);  // path 1's detour is not in its map

  // A low-level weight of ~0 is never drawn, whatever the score.
  seg.paths[0].log_weight = -1e6;
  seg.paths[1].log_weight = 0;
  high.processSegment(seg, scans, 1, rng);
  for (std::size_t i = 0; i < pf.particles().size(); ++i) EXPECT_EQ(pf.path(i).back().tag, 1u);

  // Scans and paths must agree.
  EXPECT_THROW(high.processSegment(seg, {&sensor}, 1, rng), InvalidArgument);
  EXPECT_THROW(high.processSegment(seg, scans, 0, rng), InvalidArgument);
}

TEST(Hierarchy, LikelihoodPowerScalesTheSegmentsLogLikelihood) {
  // The setting of the test above without resampling: a particle that drew path 1 scores 3
  // less than one that drew path 0 (-0.5 - 0.5 against -3.5 - 0.5); with likelihood_power p
  // the gap between their log weights is 3p.
  SegmentSummary seg = twoPaths();
  FloorSensor sensor;
  const std::vector<const SensorModel<BinaryCell>*> scans{&sensor, &sensor};
  for (const double power : {1.0, 0.25}) {
    FilterOptions opt;
    opt.particles = 64;
    opt.resample_ess_fraction = 0;  // keep the weights as scored
    opt.likelihood_power = power;
    HighLevelFilter<BinaryCell> high(opt, {10, 0.5, 0});
    Rng rng(11);
    EXPECT_FALSE(high.processSegment(seg, scans, 1, rng).resampled);
    const auto& pf = high.filter();
    double lw[2] = {NAN, NAN};
    for (std::size_t i = 0; i < pf.particles().size(); ++i)
      lw[pf.path(i).back().tag] = pf.particles()[i].log_weight;
    ASSERT_FALSE(std::isnan(lw[0]) || std::isnan(lw[1])) << "both paths drawn";
    EXPECT_NEAR(lw[0] - lw[1], 3 * power, 1e-9) << power;
  }
}

TEST(Hierarchy, ScanStrideSkipsStepsAndMissingScansAreSkipped) {
  SegmentSummary seg;
  seg.paths.resize(1);
  seg.paths[0].poses = {{1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  FloorSensor sensor;
  FilterOptions opt;
  opt.particles = 2;
  HighLevelFilter<BinaryCell> high(opt, {0, 0.5, 0});
  Rng rng(3);
  // Stride 2 scores and inserts steps 1 and 3 (x = 2 and x = 4); step 3 has no scan.
  high.processSegment(seg, {&sensor, &sensor, &sensor, nullptr}, 2, rng);
  const auto& pf = high.filter();
  const NodeId n = pf.particles()[0].node;
  EXPECT_EQ(pf.map().read(n, {1, 0}), nullptr);
  EXPECT_NE(pf.map().read(n, {2, 0}), nullptr);
  EXPECT_EQ(pf.map().read(n, {3, 0}), nullptr);
  EXPECT_EQ(pf.map().read(n, {4, 0}), nullptr);
}

}  // namespace
}  // namespace dpmap
