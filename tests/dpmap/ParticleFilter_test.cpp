// The particle filter: determinism, thread-count invariance, tracking on a toy problem,
// tree invariants through real steps, and bad input.

#include "dpmap/ParticleFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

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
              std::size_t K = 1,
              FilterOptions::Selection selection = FilterOptions::Selection::kPool) {
  FilterOptions opt;
  opt.particles = P;
  opt.threads = threads;
  opt.resampling = scheme;
  opt.proposals_per_particle = K;
  opt.selection = selection;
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

// A motion model that refuses every proposal beyond x = limit (as the app refuses a step that
// would grow the map beyond its limit).
class RefusingOdometry : public MotionModel {
 public:
  explicit RefusingOdometry(double limit_x) : limit_x_(limit_x) {}
  Pose2 sample(const Pose2& from, const Pose2& u, Rng& rng) const override {
    const Pose2 p = NoisyOdometry(0.2).sample(from, u, rng);
    if (p.x_m > limit_x_) throw std::runtime_error("refused");
    return p;
  }

 private:
  double limit_x_;
};

TEST(ParticleFilter, AMotionModelThatThrowsLeavesTheFilterAsItWas) {
  for (std::size_t threads : {1u, 3u}) {
    FilterOptions opt;
    opt.particles = 20;
    opt.threads = threads;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    const NoisyOdometry motion(0.2);
    Rng rng(4);
    for (int t = 1; t <= 10; ++t)
      pf.processStep({0.1, 0, 0}, motion, WallSensor(10.0 - 0.1 * t, 10.0), rng);
    const std::vector<Particle> before = pf.particles();
    const std::size_t best = pf.bestParticle(), entries = pf.map().entryCount();
    const std::size_t nodes = pf.map().tree().size();
    const auto path = pf.path(best);
    EXPECT_THROW(pf.processStep({50.0, 0, 0}, RefusingOdometry(20.0), WallSensor(1.0, 10.0), rng),
                 std::runtime_error);
    EXPECT_TRUE(samePoses(pf.particles(), before));
    EXPECT_EQ(pf.generationCount(), 10u);
    EXPECT_EQ(pf.bestParticle(), best);
    EXPECT_EQ(pf.map().entryCount(), entries);
    EXPECT_EQ(pf.map().tree().size(), nodes);
    const auto again = pf.path(best);
    ASSERT_EQ(again.size(), path.size());
    for (std::size_t i = 0; i < path.size(); ++i) {
      EXPECT_EQ(again[i].generation, path[i].generation);
      EXPECT_EQ(again[i].pose.x_m, path[i].pose.x_m);
    }
    // And it goes on as a filter does.
    pf.processStep({0.1, 0, 0}, motion, WallSensor(8.9, 10.0), rng);
    EXPECT_EQ(pf.generationCount(), 11u);
    EXPECT_EQ(pf.path(pf.bestParticle()).back().generation, 11u);
  }
}

TEST(ParticleFilter, SeveralProposalsPerParticle) {
  const auto r = run(30, 2, 8, ResamplingScheme::kSystematic, 5);
  EXPECT_EQ(r.particles.size(), 30u);
  double mean = 0;
  for (const auto& p : r.particles) mean += p.pose.x_m / r.particles.size();
  EXPECT_NEAR(mean, 6.0, 0.05);
}

// A penetration-like sensor that writes rays of cells around the pose, several of them through
// the same cells, with float additions that would differ if reordered; the likelihood reads
// the same cells. With `deltas` it asks the filter for the recorded-delta write path.
class RaySensor : public SensorModel<PenetrationCell> {
 public:
  RaySensor(bool deltas, int step) : deltas_(deltas), step_(step) {}
  static CellIndex at(const Pose2& p, int ray, int k) {
    const double a = p.theta_rad + ray * 0.7;
    return {static_cast<int32_t>(std::floor((p.x_m + 0.05 * k * std::cos(a)) / 0.1)),
            static_cast<int32_t>(std::floor((p.y_m + 0.05 * k * std::sin(a)) / 0.1))};
  }
  double logLikelihood(const Pose2& pose, const MapView<PenetrationCell>& map) const override {
    double ll = 0;
    for (int ray = 0; ray < 9; ++ray)
      for (int k = 0; k < 30; ++k)
        if (const PenetrationCell* c = map.read(at(pose, ray, k))) ll -= 0.01 * c->h / (1 + c->d_m);
    return ll;
  }
  void insert(const Pose2& pose, MapUpdate<PenetrationCell>& map) const override {
    for (int ray = 0; ray < 9; ++ray)
      for (int k = 0; k < 30; ++k) {
        PenetrationCell& c = map.cell(at(pose, ray, k));
        c.d_m += 0.05f + 1e-4f * static_cast<float>(k + ray + step_);
        if (k == 29 || (k + step_) % 7 == 0) c.h += 0.5f;
      }
  }
  bool insertsDeltas() const override { return deltas_; }

 private:
  bool deltas_;
  int step_;
};

// Every particle's map in `a` and in `b`, cell by cell, bit for bit (not just close). Returns
// the known cells compared.
std::size_t expectSameMaps(const ParticleFilter<PenetrationCell>& a,
                           const ParticleFilter<PenetrationCell>& b) {
  std::size_t compared = 0;
  a.map().cells().forEachCell([&](CellIndex c, const auto&) {
    for (std::size_t i = 0; i < a.particles().size(); ++i) {
      const PenetrationCell* va = a.map().read(a.particles()[i].node, c);
      const PenetrationCell* vb = b.map().read(b.particles()[i].node, c);
      ASSERT_EQ(va == nullptr, vb == nullptr);
      if (va) {
        ASSERT_EQ(va->d_m, vb->d_m);
        ASSERT_EQ(va->h, vb->h);
        ++compared;
      }
    }
  });
  return compared;
}

TEST(ParticleFilter, RecordedDeltasWriteExactlyWhatDirectWritesDo) {
  FilterOptions opt;
  opt.particles = 40;
  opt.threads = 2;
  ParticleFilter<PenetrationCell> direct(opt, {0, 0, 0}), deltas(opt, {0, 0, 0});
  NoisyOdometry motion(0.3);
  Rng ra(9), rb(9);
  for (int t = 0; t < 40; ++t) {
    direct.processStep({0.1, 0, 0.05}, motion, RaySensor(false, t), ra);
    deltas.processStep({0.1, 0, 0.05}, motion, RaySensor(true, t), rb);
    ASSERT_TRUE(samePoses(direct.particles(), deltas.particles())) << "step " << t;
    ASSERT_EQ(direct.map().entryCount(), deltas.map().entryCount()) << "step " << t;
  }
  EXPECT_GT(expectSameMaps(direct, deltas), 1000u);
}

// The recorded deltas applied in batches of particles (FilterOptions::write_batch_deltas)
// give the same filter as one batch: poses, weights, and every particle's map bit for bit.
// RaySensor records 270 deltas per particle: a budget of 1 or 270 makes one particle per
// batch, 1000 three, 0 one batch.
TEST(ParticleFilter, DeltasAppliedInBatchesWriteWhatOneBatchDoes) {
  FilterOptions opt;
  opt.particles = 40;
  opt.threads = 2;
  opt.write_batch_deltas = 0;
  ParticleFilter<PenetrationCell> whole(opt, {0, 0, 0});
  std::vector<std::unique_ptr<ParticleFilter<PenetrationCell>>> batched;
  const std::vector<std::size_t> budgets = {1, 270, 1000, 5000};
  for (std::size_t b : budgets) {
    opt.write_batch_deltas = b;
    opt.threads = b == 1000 ? 1 : 2;
    batched.push_back(std::make_unique<ParticleFilter<PenetrationCell>>(opt, Pose2{0, 0, 0}));
  }
  NoisyOdometry motion(0.3);
  Rng r0(5);
  std::vector<Rng> rngs(budgets.size(), Rng(5));
  // Batches of n groups after a first one of one group (no count seen yet) in the first step.
  const auto expected = [](std::size_t groups, std::size_t n, bool first) {
    return first ? 1 + (groups - 1 + n - 1) / n : (groups + n - 1) / n;
  };
  std::size_t most_groups = 0;
  for (int t = 0; t < 30; ++t) {
    const StepStats s0 = whole.processStep({0.1, 0, 0.05}, motion, RaySensor(true, t), r0);
    ASSERT_EQ(s0.write_batches, 1u);
    std::size_t groups = 0;  // the writing groups: one batch each under the budget of 1
    for (std::size_t k = 0; k < budgets.size(); ++k) {
      const StepStats s =
          batched[k]->processStep({0.1, 0, 0.05}, motion, RaySensor(true, t), rngs[k]);
      ASSERT_TRUE(samePoses(whole.particles(), batched[k]->particles()))
          << "budget " << budgets[k] << ", step " << t;
      ASSERT_EQ(whole.map().entryCount(), batched[k]->map().entryCount());
      for (std::size_t i = 0; i < opt.particles; ++i)
        ASSERT_EQ(whole.particles()[i].log_weight, batched[k]->particles()[i].log_weight);
      if (k == 0) groups = s.write_batches;
      const std::size_t n = std::max<std::size_t>(1, budgets[k] / 270);
      EXPECT_EQ(s.write_batches, expected(groups, n, t == 0))
          << "budget " << budgets[k] << ", step " << t;
    }
    most_groups = std::max(most_groups, groups);
  }
  EXPECT_GT(most_groups, 18u);  // every budget made several batches at some step
  for (const auto& pf : batched) EXPECT_GT(expectSameMaps(whole, *pf), 1000u);
}

// A naive full copy of one particle's map: every cell's value, written in place.
class NaiveMap final : public MapUpdate<PenetrationCell> {
 public:
  PenetrationCell& cell(CellIndex c, bool* was_unknown = nullptr) override {
    if (was_unknown) *was_unknown = cells.count(c) == 0;
    return cells[c];
  }
  const PenetrationCell* before(CellIndex c) const override {
    const auto it = cells.find(c);
    return it == cells.end() ? nullptr : &it->second;
  }
  std::map<CellIndex, PenetrationCell> cells;
};

// Compares every particle's map, cell by cell and bit by bit, with a naive full copy: `seed`
// replayed, then the RaySensor scans of the particle's own path. Returns the cells compared.
template <class Seed>
std::size_t expectNaiveMaps(const ParticleFilter<PenetrationCell>& pf, bool deltas, Seed&& seed,
                            const char* when) {
  std::size_t compared = 0;
  for (std::size_t i = 0; i < pf.particles().size(); ++i) {
    NaiveMap naive;
    seed(naive);
    for (const PathPoint& pp : pf.path(i))
      if (pp.generation >= 1)
        RaySensor(deltas, static_cast<int>(pp.generation - 1)).insert(pp.pose, naive);
    std::size_t known = 0;
    pf.map().cells().forEachCell([&](CellIndex c, const auto&) {
      const PenetrationCell* got = pf.map().read(pf.particles()[i].node, c);
      const auto want = naive.cells.find(c);
      ASSERT_EQ(got != nullptr, want != naive.cells.end())
          << when << ", particle " << i << ", cell " << c.x << " " << c.y;
      if (!got) return;
      ASSERT_EQ(got->d_m, want->second.d_m) << when << ", particle " << i;
      ASSERT_EQ(got->h, want->second.h) << when << ", particle " << i;
      ++known;
    });
    EXPECT_EQ(known, naive.cells.size()) << when << ", particle " << i;
    compared += known;
  }
  return compared;
}

// insertShared (hierarchical SLAM's seeded segment map): every particle's map, before and
// after real steps, is exactly the seed followed by its own lineage's scans, as a naive full
// copy replayed along the particle's path gives it; for direct and recorded writes, 1 and 7
// particles.
TEST(ParticleFilter, InsertSharedSeedsEveryParticlesMapAsANaiveCopyDoes) {
  const auto seedScans = [](MapUpdate<PenetrationCell>& m) {
    RaySensor(false, 100).insert({0.2, -0.1, 0.3}, m);
    RaySensor(false, 101).insert({-0.3, 0.25, -1.0}, m);
  };
  for (const bool deltas : {false, true})
    for (const std::size_t P : {std::size_t{1}, std::size_t{7}}) {
      FilterOptions opt;
      opt.particles = P;
      opt.threads = 2;
      ParticleFilter<PenetrationCell> pf(opt, {0, 0, 0});
      pf.insertShared(seedScans);
      NaiveMap seed;
      seedScans(seed);
      ASSERT_GT(seed.cells.size(), 100u);
      EXPECT_EQ(expectNaiveMaps(pf, deltas, seedScans, "after the seed"), P * seed.cells.size());
      NoisyOdometry motion(0.3);
      Rng rng(5);
      for (int t = 0; t < 12; ++t)
        pf.processStep({0.1, 0, 0.05}, motion, RaySensor(deltas, t), rng);
      EXPECT_GT(expectNaiveMaps(pf, deltas, seedScans, "after 12 steps"), P * seed.cells.size());
      EXPECT_THROW(pf.insertShared(seedScans), InvalidArgument);  // only before the first step
    }
}

// Particles drawn from one proposal share one node, which takes the write, each with an empty
// leaf of its own (AncestryTree::addCopy). Resampling at every step, with 1 and 3 proposals
// per particle and direct and recorded writes: every particle's map is exactly its naive
// copy, copies happen, and the tree stays minimal.
TEST(ParticleFilter, ParticlesDrawnFromOneProposalSeeExactlyTheirNaiveMaps) {
  const auto noSeed = [](MapUpdate<PenetrationCell>&) {};
  for (const bool deltas : {false, true})
    for (const std::size_t K : {std::size_t{1}, std::size_t{3}}) {
      FilterOptions opt;
      opt.particles = 12;
      opt.proposals_per_particle = K;
      opt.resample_ess_fraction = 1;
      opt.resampling = ResamplingScheme::kMultinomial;
      opt.threads = 2;
      ParticleFilter<PenetrationCell> pf(opt, {0, 0, 0});
      NoisyOdometry motion(0.3);
      Rng rng(17);
      std::size_t copies = 0;
      for (int t = 0; t < 16; ++t) {
        const StepStats st = pf.processStep({0.1, 0, 0.05}, motion, RaySensor(deltas, t), rng);
        std::vector<NodeId> leaves;
        for (std::size_t i = 0; i < opt.particles; ++i) {
          const Particle& p = pf.particles()[i];
          leaves.push_back(p.node);
          copies += pf.map().tree().node(p.node).path.empty();
          const PathPoint last = pf.path(i).back();  // the particle's own pose, this generation
          ASSERT_EQ(last.generation, static_cast<uint64_t>(t + 1));
          ASSERT_TRUE(last.pose.x_m == p.pose.x_m && last.pose.y_m == p.pose.y_m &&
                      last.pose.theta_rad == p.pose.theta_rad)
              << "step " << t << ", particle " << i;
        }
        ASSERT_EQ(pf.map().tree().checkInvariants(leaves), "") << "step " << t;
        EXPECT_LE(st.tree_nodes, 2 * opt.particles - 1);
        if (t % 5 == 4) {
          const std::string when = "step " + std::to_string(t) + ", K " + std::to_string(K);
          EXPECT_GT(expectNaiveMaps(pf, deltas, noSeed, when.c_str()), 1000u);
        }
      }
      EXPECT_GT(copies, 16u) << "K " << K;  // some particles were copies at most steps
    }
}

// Pre-scoring (DP-SLAM 0.1.1): with K proposals per particle and prescore_keep = k, only the
// best k * P proposals by the quick score (or the best k of each particle's K) get the full
// score; the rest weigh zero.
struct ScoredCalls {
  struct Quick {
    uint64_t tag;
    double from_x, x;  // the parent's x (identifies it here) and the proposal's
  };
  std::mutex mu;
  std::vector<Quick> quick;
  std::vector<uint64_t> full;  // tags that got the full score
};

StepStats prescoredStep(ParticleFilter<BinaryCell>& pf, ScoredCalls& calls, Rng& rng) {
  return pf.generation(
      [](const Pose2& from, Rng& r, uint64_t& tag) {
        tag = r();
        return Pose2{from.x_m + r.uniform(), from.y_m, from.theta_rad};
      },
      [&](const Pose2&, const Pose2&, uint64_t tag, const MapView<BinaryCell>&) {
        std::lock_guard<std::mutex> lock(calls.mu);
        calls.full.push_back(tag);
        return 0.0;  // every fully scored proposal is as likely as any other
      },
      [](const Pose2&, const Pose2&, uint64_t, MapUpdate<BinaryCell>&) {}, false, rng,
      [&](const Pose2& from, const Pose2& pose, uint64_t tag, const MapView<BinaryCell>&) {
        std::lock_guard<std::mutex> lock(calls.mu);
        calls.quick.push_back({tag, from.x_m, pose.x_m});
        return pose.x_m;  // the quick score prefers larger x
      });
}

// The tags of the `keep` largest x among `q`.
std::vector<uint64_t> bestTags(std::vector<ScoredCalls::Quick> q, std::size_t keep) {
  std::sort(q.begin(), q.end(), [](const auto& a, const auto& b) { return a.x > b.x; });
  std::vector<uint64_t> tags;
  for (std::size_t k = 0; k < keep && k < q.size(); ++k) tags.push_back(q[k].tag);
  std::sort(tags.begin(), tags.end());
  return tags;
}

TEST(ParticleFilter, PrescoringFullyScoresOnlyTheBestProposals) {
  for (const bool per_particle : {false, true}) {
    FilterOptions opt;
    opt.particles = 4;
    opt.proposals_per_particle = 6;
    opt.prescore_keep = 2;
    opt.prescore_per_particle = per_particle;
    opt.threads = 3;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(4);
    std::size_t single_parents_checked = 0;
    for (int t = 0; t < 20; ++t) {
      ScoredCalls calls;
      prescoredStep(pf, calls, rng);  // K > 1 resamples every step: the weights stay equal
      ASSERT_EQ(calls.quick.size(), 24u);
      ASSERT_EQ(calls.full.size(), 8u);
      std::sort(calls.full.begin(), calls.full.end());
      if (!per_particle) {
        EXPECT_EQ(calls.full, bestTags(calls.quick, 8)) << "step " << t;
        continue;
      }
      // Each parent's two best, and nothing else. Parents are told apart by their x; two
      // particles resampled from one proposal share it (a group of m parents, 6m proposals):
      // then only the count 2m is checked.
      std::vector<uint64_t> expected;
      std::vector<double> parents;
      for (const auto& q : calls.quick)
        if (std::find(parents.begin(), parents.end(), q.from_x) == parents.end())
          parents.push_back(q.from_x);
      for (double px : parents) {
        std::vector<ScoredCalls::Quick> mine;
        for (const auto& q : calls.quick)
          if (q.from_x == px) mine.push_back(q);
        const std::size_t m = mine.size() / 6;
        ASSERT_EQ(mine.size(), 6 * m);
        std::size_t chosen = 0;
        for (const auto& q : mine)
          chosen += std::binary_search(calls.full.begin(), calls.full.end(), q.tag) ? 1 : 0;
        EXPECT_EQ(chosen, 2 * m) << "step " << t;
        if (m == 1) {
          for (uint64_t tag : bestTags(mine, 2)) expected.push_back(tag);
          ++single_parents_checked;
        } else {
          for (const auto& q : mine)
            if (std::binary_search(calls.full.begin(), calls.full.end(), q.tag))
              expected.push_back(q.tag);
        }
      }
      std::sort(expected.begin(), expected.end());
      EXPECT_EQ(calls.full, expected) << "step " << t;
    }
    if (per_particle) {
      EXPECT_GT(single_parents_checked, 30u);
    }
  }
}

// Proposals are scored in the Z-order of the poses they were drawn from (PoseOrder), not in
// index order; each must still get its own score, with and without pre-scoring.
// Every score and quick score reads the map of the particle its proposal was drawn from, also
// when the reads go through the thread's memo (copies of one node and the K proposals of one
// particle, scored one after the other) and across the threads' chunks. Each node writes its
// own random values into a row of cells, so different maps read differently; the expected
// reads come from DPMap::read on the particle's node before the step.
TEST(ParticleFilter, EveryScoreReadsItsOwnParticlesMap) {
  constexpr int kCells = 24;
  const auto readRow = [](const MapView<PenetrationCell>& view) {
    // Both ways the sensor models read: values (through the thread's memo) and pointers.
    CellIndex cells[kCells];
    PenetrationCell values[kCells];
    bool known[kCells];
    const PenetrationCell* got[kCells];
    for (int k = 0; k < kCells; ++k) cells[k] = {k, k % 3};
    view.readValues(cells, kCells, values, known);
    view.readMany(cells, kCells, got);
    std::vector<float> row;
    for (int k = 0; k < kCells; ++k) row.push_back(known[k] ? values[k].d_m : -1.0f);
    for (int k = 0; k < kCells; ++k) row.push_back(got[k] ? got[k]->d_m : -1.0f);
    return row;
  };
  for (const std::size_t K : {std::size_t{1}, std::size_t{3}})
    for (const std::size_t threads : {std::size_t{1}, std::size_t{3}}) {
      FilterOptions opt;
      opt.particles = 30;
      opt.proposals_per_particle = K;
      opt.prescore_keep = K > 1 ? 2 : 0;
      opt.resample_ess_fraction = 1;
      opt.resampling = ResamplingScheme::kMultinomial;
      opt.threads = threads;
      ParticleFilter<PenetrationCell> pf(opt, {0, 0, 0});
      Rng rng(3);
      std::mutex mu;
      std::size_t reads = 0, wrong = 0;
      std::vector<std::pair<Pose2, std::vector<float>>> expected;  // by the particle's pose
      const auto check = [&](const Pose2& from, const MapView<PenetrationCell>& view) {
        const std::vector<float> row = readRow(view);
        std::lock_guard<std::mutex> lock(mu);
        ++reads;
        for (const auto& [pose, want] : expected)
          if (pose.x_m == from.x_m && pose.y_m == from.y_m && pose.theta_rad == from.theta_rad) {
            wrong += row != want;
            return 0.5 * static_cast<double>(row[0]);
          }
        ++wrong;  // a parent pose that is no particle's
        return 0.0;
      };
      for (int t = 0; t < 12; ++t) {
        expected.clear();
        for (const Particle& p : pf.particles())
          expected.emplace_back(p.pose, readRow(NodeMapView<PenetrationCell>(pf.map(), p.node)));
        pf.generation(
            [](const Pose2& p, Rng& r, uint64_t& tag) {
              tag = r();
              return Pose2{p.x_m + r.uniform(), p.y_m + r.uniform(), r.uniform() - 0.5};
            },
            [&](const Pose2& from, const Pose2&, uint64_t, const MapView<PenetrationCell>& v) {
              return check(from, v);
            },
            [&](const Pose2&, const Pose2&, uint64_t tag, MapUpdate<PenetrationCell>& update) {
              Rng r(tag);
              for (int k = 0; k < kCells; ++k)
                if (r() % 3 == 0) update.cell({k, k % 3}).d_m += static_cast<float>(r.uniform());
            },
            t % 2 == 0, rng,
            [&](const Pose2& from, const Pose2&, uint64_t, const MapView<PenetrationCell>& v) {
              return check(from, v);
            });
      }
      EXPECT_EQ(wrong, 0u) << "K " << K << ", threads " << threads;
      EXPECT_GE(reads, 12 * opt.particles) << "K " << K << ", threads " << threads;
    }
}

TEST(ParticleFilter, EveryProposalGetsItsOwnScoreInAnyScoringOrder) {
  for (const std::size_t keep : {0u, 2u}) {
    FilterOptions opt;
    opt.particles = 40;
    opt.proposals_per_particle = keep ? 3 : 1;
    opt.prescore_keep = keep;
    opt.prescore_per_particle = true;
    opt.selection = FilterOptions::Selection::kPerParticle;
    opt.resample_ess_fraction = 0;  // never resample: particle i keeps a proposal of its own
    opt.threads = 1;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(5);
    const auto f = [](const Pose2& p) { return std::sin(3 * p.x_m) + p.y_m - 0.5 * p.theta_rad; };
    std::vector<Pose2> scored, prescored, from;  // in the order the scores were called
    const auto step = [&] {
      scored.clear();
      prescored.clear();
      from.clear();
      pf.generation(
          [](const Pose2& p, Rng& r, uint64_t&) {
            return Pose2{p.x_m + 4 * r.uniform(), p.y_m + 4 * r.uniform(), r.uniform() - 0.5};
          },
          [&](const Pose2& parent, const Pose2& pose, uint64_t, const MapView<BinaryCell>&) {
            scored.push_back(pose);
            from.push_back(parent);
            return f(pose);
          },
          [](const Pose2&, const Pose2&, uint64_t, MapUpdate<BinaryCell>&) {}, false, rng,
          [&](const Pose2&, const Pose2& pose, uint64_t, const MapView<BinaryCell>&) {
            prescored.push_back(pose);
            return f(pose);
          });
    };
    step();  // from one pose to 40
    std::vector<Pose2> parents;
    std::vector<double> before;
    for (const auto& p : pf.particles()) {
      parents.push_back(p.pose);
      before.push_back(p.log_weight);
    }
    step();
    const auto& ps = pf.particles();
    ASSERT_EQ(ps.size(), 40u);
    ASSERT_EQ(scored.size(), keep ? 80u : 40u);
    EXPECT_EQ(prescored.size(), keep ? 120u : 0u);
    const auto same = [](const Pose2& a, const Pose2& b) {
      return a.x_m == b.x_m && a.y_m == b.y_m && a.theta_rad == b.theta_rad;
    };
    // The calls did not come in index order (so the check below is not vacuous)...
    if (!keep) {
      EXPECT_FALSE(std::equal(from.begin(), from.end(), parents.begin(), same));
    }
    // ...yet each particle's weight is its own proposal's score (one proposal each), or with
    // three proposals at least its chosen one was fully scored.
    for (std::size_t i = 0; i < ps.size(); ++i) {
      EXPECT_TRUE(std::any_of(scored.begin(), scored.end(), [&](const Pose2& q) {
        return same(q, ps[i].pose);
      })) << i;
      if (!keep) {
        EXPECT_NEAR(ps[i].log_weight - ps[0].log_weight,
                    before[i] - before[0] + f(ps[i].pose) - f(ps[0].pose), 1e-9)
            << i;
      }
    }
  }
}

TEST(ParticleFilter, PrescoringCountsAndThreadInvariance) {
  const auto go = [](std::size_t threads) {
    FilterOptions opt;
    opt.particles = 12;
    opt.proposals_per_particle = 5;
    opt.prescore_keep = 2;
    opt.threads = threads;
    opt.resampling = ResamplingScheme::kSystematic;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(17);
    for (int t = 0; t < 10; ++t) {
      ScoredCalls calls;
      prescoredStep(pf, calls, rng);
      EXPECT_EQ(calls.quick.size(), 60u);
      EXPECT_EQ(calls.full.size(), 24u);
    }
    return pf.particles();
  };
  const auto one = go(1);
  EXPECT_TRUE(samePoses(one, go(2)));
  EXPECT_TRUE(samePoses(one, go(5)));
}

TEST(ParticleFilter, PerParticleSelectionTracksAndIsThreadInvariant) {
  const auto per = FilterOptions::Selection::kPerParticle;
  const auto one = run(30, 1, 8, ResamplingScheme::kSystematic, 5, per);
  double mean = 0;
  for (const auto& p : one.particles) mean += p.pose.x_m / one.particles.size();
  EXPECT_NEAR(mean, 6.0, 0.05);
  for (std::size_t threads : {2u, 3u})
    EXPECT_TRUE(samePoses(one.particles,
                          run(30, threads, 8, ResamplingScheme::kSystematic, 5, per).particles))
        << threads << " threads";
  // Not the pool's answer: the per-particle draws and weights differ.
  EXPECT_FALSE(samePoses(one.particles, run(30, 1, 8, ResamplingScheme::kSystematic, 5).particles));
}

// Per-particle selection without resampling: every particle extends its own path by one of its
// own K proposals, and its new weight is its old one times the mean likelihood of its fully
// scored proposals (normalised over the particles). With pre-scoring per particle only the
// best prescore_keep of each particle's K are scored; the mean is over those. With pre-scoring
// over all P * K, a particle has from 0 to K scored proposals (none: weight zero).
TEST(ParticleFilter, PerParticleSelectionKeepsLineagesAndWeighsByTheMeanLikelihood) {
  for (const auto& [keep, prescore_per_particle] :
       {std::pair<std::size_t, bool>{0, true}, {2, true}, {2, false}}) {
    const std::size_t P = 5, K = 4;
    FilterOptions opt;
    opt.particles = P;
    opt.proposals_per_particle = K;
    opt.selection = FilterOptions::Selection::kPerParticle;
    opt.resample_ess_fraction = 0;  // never resample
    opt.prescore_keep = keep;
    opt.prescore_per_particle = prescore_per_particle;
    opt.threads = 1;  // proposals are sampled in order: the counter below is the index j
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(17);
    std::vector<std::vector<PathPoint>> before(P);
    std::size_t unequal_counts = 0;
    for (int t = 0; t < 15; ++t) {
      for (std::size_t i = 0; i < P; ++i) before[i] = pf.path(i);
      std::vector<double> prev_lw(P);
      for (std::size_t i = 0; i < P; ++i) prev_lw[i] = pf.particles()[i].log_weight;
      uint64_t counter = 0;
      std::mutex mu;
      std::vector<std::pair<uint64_t, double>> scored;  // (j, log-likelihood)
      pf.generation(
          [&](const Pose2& from, Rng& r, uint64_t& tag) {
            tag = counter++;
            return Pose2{from.x_m + r.uniform(), from.y_m + r.uniform(), from.theta_rad};
          },
          [&](const Pose2&, const Pose2& pose, uint64_t tag, const MapView<BinaryCell>&) {
            const double ll = -3.0 * pose.x_m + std::sin(static_cast<double>(tag));
            std::lock_guard<std::mutex> lock(mu);
            scored.emplace_back(tag, ll);
            return ll;
          },
          [](const Pose2&, const Pose2&, uint64_t, MapUpdate<BinaryCell>&) {}, false, rng,
          [](const Pose2&, const Pose2& pose, uint64_t, const MapView<BinaryCell>&) {
            return pose.y_m;
          });
      ASSERT_EQ(scored.size(), keep == 0 ? P * K : P * keep);
      std::vector<double> expected(P);
      for (std::size_t i = 0; i < P; ++i) {
        double sum = 0;
        std::size_t n = 0;
        for (const auto& [j, ll] : scored)
          if (j / K == i) {
            sum += std::exp(ll);
            ++n;
          }
        if (prescore_per_particle) {
          ASSERT_EQ(n, keep == 0 ? K : keep);
        }
        expected[i] = n == 0 ? -std::numeric_limits<double>::infinity()
                             : prev_lw[i] + std::log(sum / static_cast<double>(n));
        unequal_counts += n != (keep == 0 ? K : keep) ? 1 : 0;
      }
      double norm = -std::numeric_limits<double>::infinity();
      for (double e : expected) norm = std::max(norm, e);
      double z = 0;
      for (double e : expected) z += std::exp(e - norm);
      for (std::size_t i = 0; i < P; ++i) {
        const std::vector<PathPoint> now = pf.path(i);
        ASSERT_EQ(now.size(), before[i].size() + 1);
        for (std::size_t g = 0; g < before[i].size(); ++g) {
          EXPECT_EQ(now[g].generation, before[i][g].generation);
          EXPECT_EQ(now[g].pose.x_m, before[i][g].pose.x_m);
        }
        const uint64_t j = now.back().tag;
        EXPECT_EQ(j / K, i) << "step " << t << ": particle " << i << " took another's proposal";
        if (expected[i] == -std::numeric_limits<double>::infinity()) {
          EXPECT_EQ(pf.particles()[i].log_weight, expected[i]);
          continue;
        }
        EXPECT_TRUE(std::any_of(scored.begin(), scored.end(), [&](const auto& s) {
          return s.first == j;
        })) << "an unscored proposal was kept";
        EXPECT_NEAR(pf.particles()[i].log_weight, expected[i] - norm - std::log(z), 1e-9);
      }
    }
    if (!prescore_per_particle) {
      EXPECT_GT(unequal_counts, 10u);  // the mean, not the sum, is what was checked
    }
  }
}

// Each particle's choice among its K follows their likelihoods (one particle, 4000 steps).
TEST(ParticleFilter, PerParticleSelectionDrawsByLikelihood) {
  FilterOptions opt;
  opt.particles = 1;
  opt.proposals_per_particle = 4;
  opt.selection = FilterOptions::Selection::kPerParticle;
  opt.threads = 1;
  ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
  Rng rng(3);
  std::vector<int> chosen(4, 0);
  const int steps = 4000;
  for (int t = 0; t < steps; ++t) {
    uint64_t counter = 0;
    pf.generation(
        [&](const Pose2& from, Rng&, uint64_t& tag) {
          tag = counter++;
          return from;
        },
        [](const Pose2&, const Pose2&, uint64_t tag, const MapView<BinaryCell>&) {
          return std::log(0.1 * static_cast<double>(tag + 1));  // 0.1, 0.2, 0.3, 0.4
        },
        [](const Pose2&, const Pose2&, uint64_t, MapUpdate<BinaryCell>&) {}, false, rng);
    ++chosen.at(pf.path(0).back().tag);
  }
  for (int k = 0; k < 4; ++k)  // binomial std <= 0.008
    EXPECT_NEAR(chosen[k] / static_cast<double>(steps), 0.1 * (k + 1), 0.03) << "proposal " << k;
}

TEST(ParticleFilter, LikelihoodPowerScalesEveryLogLikelihood) {
  // Same seed, same proposals; without resampling, the gaps between the particles' log weights
  // after two steps are `power` times the plain ones.
  const auto weights = [](double power) {
    FilterOptions opt;
    opt.particles = 16;
    opt.resample_ess_fraction = 0;
    opt.likelihood_power = power;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    NoisyOdometry motion(0.2);
    Rng rng(9);
    for (int t = 1; t <= 2; ++t) {
      const WallSensor sensor(10.0 - 0.1 * t, 10.0);
      EXPECT_FALSE(pf.processStep({0.1, 0, 0}, motion, sensor, rng).resampled);
    }
    std::vector<double> gaps;
    for (const Particle& p : pf.particles())
      gaps.push_back(p.log_weight - pf.particles()[0].log_weight);
    return gaps;
  };
  const std::vector<double> plain = weights(1), tempered = weights(0.25);
  ASSERT_EQ(plain.size(), tempered.size());
  double spread = 0;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_NEAR(tempered[i], 0.25 * plain[i], 1e-9 * (1 + std::abs(plain[i]))) << i;
    spread = std::max(spread, std::abs(plain[i]));
  }
  EXPECT_GT(spread, 1.0);  // the particles' weights do differ
  FilterOptions bad;
  for (const double power : {0.0, -0.5, 1.5, std::nan("")}) {
    bad.likelihood_power = power;
    EXPECT_THROW(ParticleFilter<BinaryCell>(bad, {0, 0, 0}), InvalidArgument) << power;
  }
}

TEST(ParticleFilter, AdaptivePowerMeetsTheTargetConditionalEss) {
  // A sharp sensor (the wall's range to 5 mm): untempered, one step leaves a handful of
  // hypotheses; the adaptive power is the one whose conditional ESS is the target, checked
  // here from the particles' own weights; a sensor that cannot tell poses apart is not
  // tempered (power 1).
  for (const double target : {0.3, 0.6}) {
    FilterOptions opt;
    opt.particles = 200;
    opt.resample_ess_fraction = 0;  // keep the weights: they show the power used
    opt.adaptive_power_ess_fraction = target;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    NoisyOdometry motion(1.0);  // the step's x spread: 0.5 m, against the sensor's 5 cm
    Rng rng(4);
    const WallSensor sharp(9.5, 10.0);
    const StepStats st = pf.processStep({0.5, 0, 0}, motion, sharp, rng);
    EXPECT_LT(st.likelihood_power, 0.5) << target;
    EXPECT_GE(st.likelihood_power, opt.min_likelihood_power);
    // Weights before the step were uniform: the conditional ESS is the plain ESS / P.
    double s1 = 0, s2 = 0;
    for (const Particle& p : pf.particles()) {
      s1 += std::exp(p.log_weight);
      s2 += std::exp(2 * p.log_weight);
    }
    EXPECT_NEAR(s1 * s1 / s2 / 200.0, target, 0.02) << target;
    EXPECT_NEAR(st.ess / 200.0, target, 0.02) << target;
  }
  // With K proposals per particle the target is a share of the P particles the step keeps,
  // not of the P * K candidates: 0.3 of 50 is an ESS of 15 over the 200 proposals.
  {
    FilterOptions opt;
    opt.particles = 50;
    opt.proposals_per_particle = 4;
    opt.adaptive_power_ess_fraction = 0.3;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    NoisyOdometry motion(4.0);
    Rng rng(4);
    const StepStats st = pf.processStep({0.5, 0, 0}, motion, WallSensor(9.5, 10.0), rng);
    EXPECT_LT(st.likelihood_power, 0.5);
    EXPECT_NEAR(st.ess, 0.3 * 50, 0.02 * 50);
  }
  FilterOptions opt;
  opt.particles = 50;
  opt.adaptive_power_ess_fraction = 0.5;
  ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
  NoisyOdometry motion(0.001);
  Rng rng(4);
  const WallSensor flat(9.9, 10.0);  // every particle within a few mm of the truth
  EXPECT_EQ(pf.processStep({0.1, 0, 0}, motion, flat, rng).likelihood_power, 1.0);
  FilterOptions bad;
  bad.adaptive_power_ess_fraction = 1.0;
  EXPECT_THROW(ParticleFilter<BinaryCell>(bad, {0, 0, 0}), InvalidArgument);
  bad.adaptive_power_ess_fraction = 0.5;
  bad.min_likelihood_power = 0;
  EXPECT_THROW(ParticleFilter<BinaryCell>(bad, {0, 0, 0}), InvalidArgument);
}

// A sensor that prefers the proposal furthest along x so strongly that it takes all the weight.
class FurthestWins : public SensorModel<BinaryCell> {
 public:
  double logLikelihood(const Pose2& pose, const MapView<BinaryCell>&) const override {
    return 1e6 * pose.x_m;
  }
  void insert(const Pose2&, MapUpdate<BinaryCell>&) const override {}
};
class NoPreference : public SensorModel<BinaryCell> {
 public:
  double logLikelihood(const Pose2&, const MapView<BinaryCell>&) const override { return 0; }
  void insert(const Pose2&, MapUpdate<BinaryCell>&) const override {}
};

TEST(ParticleFilter, CommonAncestorAgeCountsTheGenerationsSinceTheLineagesMet) {
  FilterOptions opt;
  opt.particles = 8;
  NoisyOdometry motion(0.2);
  {  // Never resampled: every lineage goes back to the start.
    opt.resample_ess_fraction = 0;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(3);
    for (uint64_t t = 1; t <= 12; ++t)
      EXPECT_EQ(pf.processStep({0.1, 0, 0}, motion, NoPreference(), rng).common_ancestor_age, t);
  }
  {  // Resampled every step onto one proposal: the lineages met in this very generation.
    opt.resample_ess_fraction = 1;
    ParticleFilter<BinaryCell> pf(opt, {0, 0, 0});
    Rng rng(3);
    for (int t = 0; t < 12; ++t) {
      const StepStats st = pf.processStep({0.1, 0, 0}, motion, FurthestWins(), rng);
      EXPECT_TRUE(st.resampled);
      EXPECT_EQ(st.common_ancestor_age, 0u);
    }
  }
}

TEST(ParticleFilter, PrescoreKeepMustNotExceedTheProposals) {
  FilterOptions opt;
  opt.particles = 3;
  opt.proposals_per_particle = 2;
  opt.prescore_keep = 3;
  EXPECT_THROW(ParticleFilter<BinaryCell>(opt, {0, 0, 0}), InvalidArgument);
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
