// The particle filter: determinism, thread-count invariance, tracking on a toy problem,
// tree invariants through real steps, and bad input.

#include "dpmap/ParticleFilter.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dpmap {
namespace {

// Odometry plus Gaussian noise proportional to the distance travelled.
class NoisyOdometry : public MotionModel {
 public:
  explicit NoisyOdometry(double sigma) : sigma_(sigma) {}
  Pose2 sample(const Pose2& from, const Pose2& u, Rng& rng) const override {
    std::normal_distribution<double> n(0.0, 1.0);
    const double d = std::hypot(u.x_m, u.y_m) + 1e-3;
    return from.compose({u.x_m + sigma_ * d * n(rng), u.y_m + sigma_ * d * n(rng),
                         u.theta_rad + 0.5 * sigma_ * d * n(rng)});
  }

 private:
  double sigma_;
};

// A 1-D world: a wall at x = wall_x. The "scan" is the measured distance to the wall; the map
// records, per particle, the wall cell it saw (binary occupied), and the likelihood combines
// the range and agreement with the particle's own map.
class WallSensor : public SensorModel<BinaryCell> {
 public:
  WallSensor(double range, double wall_x) : range_(range), wall_x_(wall_x) {}
  double logLikelihood(const Pose2& pose, const MapView<BinaryCell>& map) const override {
    const double predicted = wall_x_ - pose.x_m;
    double ll = -0.5 * std::pow((range_ - predicted) / 0.05, 2);
    const CellIndex c{static_cast<int32_t>(std::floor((pose.x_m + range_) / 0.1)), 0};
    const BinaryCell* cell = map.read(c);
    if (cell && cell->occupied()) ll += 1.0;
    return ll;
  }
  void insert(const Pose2& pose, MapUpdate<BinaryCell>& map) const override {
    const CellIndex c{static_cast<int32_t>(std::floor((pose.x_m + range_) / 0.1)), 0};
    map.cell(c).state = BinaryCell::kOccupied;
  }

 private:
  double range_, wall_x_;
};

struct RunResult {
  std::vector<Particle> particles;
  std::vector<PathPoint> best_path;
};

RunResult run(std::size_t P, std::size_t threads, uint64_t seed, ResamplingScheme scheme,
              std::size_t K = 1) {
  FilterOptions opt;
  opt.particles = P;
  opt.threads = threads;
  opt.resampling = scheme;
  opt.proposals_per_particle = K;
  ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
  NoisyOdometry motion(0.2);
  Rng rng(seed);
  double true_x = 0;
  for (int t = 0; t < 60; ++t) {
    true_x += 0.1;
    const WallSensor sensor(10.0 - true_x, 10.0);
    const StepStats st = pf.processStep({0.1, 0, 0}, motion, sensor, rng);
    EXPECT_EQ(pf.map().tree().checkInvariants([&] {
      std::vector<NodeId> l;
      for (const auto& p : pf.particles()) l.push_back(p.node);
      return l;
    }()),
              "");
    EXPECT_LE(st.tree_nodes, 2 * P - 1);
    EXPECT_GE(st.ess, 1.0 - 1e-9);
    EXPECT_LE(st.ess, static_cast<double>(P * K) + 1e-9);
  }
  return {pf.particles(), pf.path(pf.bestParticle())};
}

bool samePoses(const std::vector<Particle>& a, const std::vector<Particle>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].pose.x_m != b[i].pose.x_m || a[i].pose.y_m != b[i].pose.y_m ||
        a[i].pose.theta_rad != b[i].pose.theta_rad || a[i].log_weight != b[i].log_weight)
      return false;
  return true;
}

TEST(ParticleFilter, TracksTheTruthOnAToyProblem) {
  const auto r = run(200, 1, 5, ResamplingScheme::kSystematic);
  double mean = 0;
  for (const auto& p : r.particles) mean += p.pose.x_m / r.particles.size();
  EXPECT_NEAR(mean, 6.0, 0.05);        // dead reckoning alone would spread by ~0.2*6 = 1.2 m
  ASSERT_EQ(r.best_path.size(), 61u);  // generation 0 .. 60
  EXPECT_EQ(r.best_path.front().generation, 0u);
  EXPECT_EQ(r.best_path.back().generation, 60u);
  EXPECT_NEAR(r.best_path.back().pose.x_m, 6.0, 0.1);
}

TEST(ParticleFilter, SameSeedSameResult) {
  for (auto s : {ResamplingScheme::kMultinomial, ResamplingScheme::kResidual}) {
    const auto a = run(50, 1, 11, s), b = run(50, 1, 11, s);
    EXPECT_TRUE(samePoses(a.particles, b.particles));
    const auto c = run(50, 1, 12, s);
    EXPECT_FALSE(samePoses(a.particles, c.particles));
  }
}

TEST(ParticleFilter, BitIdenticalForAnyThreadCount) {
  const auto one = run(64, 1, 21, ResamplingScheme::kStratified);
  for (std::size_t threads : {2u, 3u, 7u})
    EXPECT_TRUE(
        samePoses(one.particles, run(64, threads, 21, ResamplingScheme::kStratified).particles))
        << threads << " threads";
}

TEST(ParticleFilter, SeveralProposalsPerParticle) {
  const auto r = run(30, 2, 8, ResamplingScheme::kSystematic, 5);
  EXPECT_EQ(r.particles.size(), 30u);
  double mean = 0;
  for (const auto& p : r.particles) mean += p.pose.x_m / r.particles.size();
  EXPECT_NEAR(mean, 6.0, 0.05);
}

TEST(ParticleFilter, RejectsBadArguments) {
  FilterOptions opt;
  opt.particles = 0;
  EXPECT_THROW(ParticleFilter<BinaryCell>(opt, {0, 0, 0}), InvalidArgument);
  opt.particles = 3;
  opt.resample_ess_fraction = 1.5;
  EXPECT_THROW(ParticleFilter<BinaryCell>(opt, {0, 0, 0}), InvalidArgument);
  opt.resample_ess_fraction = 0.5;
  EXPECT_THROW(ParticleFilter<BinaryCell>(opt, {std::nan(""), 0, 0}), InvalidArgument);
  ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
  NoisyOdometry motion(0.1);
  WallSensor sensor(1.0, 1.0);
  Rng rng(1);
  EXPECT_THROW(pf.processStep({std::nan(""), 0, 0}, motion, sensor, rng), InvalidArgument);
}

}  // namespace
}  // namespace dpmap
