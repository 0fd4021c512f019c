// Benchmarks of the DP-Mapping core (Google Benchmark). Not tests: nothing here asserts a time.
//
//   ./build/tests/bench/dpmap_bench                       # everything
//   ./build/tests/bench/dpmap_bench --benchmark_filter=Sonar
//
// Synthetic but shaped like the real workloads: the robot drives a 20 m circle; the "sonar"
// sensor reads 16 beams x 11 cells (the thesis's +-5 cells around the range) and marks the 16
// endpoint cells occupied (A = 16; recorded deltas, as the thesis-binary model); the "laser"
// sensor reads and writes 180 beams x 17 cells (A ~ 3,000 traced cells, penetration payload).

#include "dpmap/ParticleFilter.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace dpmap;

const GridGeometry kGrid(0.01);  // 1 cm cells, as in the thesis

class BenchMotion : public MotionModel {
 public:
  Pose2 sample(const Pose2& from, const Pose2& u, Rng& rng) const override {
    // Cheap noise: uniform in +-1 cm / +-0.5 deg.
    const double a = rng.uniform() - 0.5, b = rng.uniform() - 0.5, c = rng.uniform() - 0.5;
    return from.compose({u.x_m + 0.02 * a, u.y_m + 0.02 * b, u.theta_rad + 0.017 * c});
  }
};

class SonarLike : public SensorModel<BinaryCell> {
 public:
  double logLikelihood(const Pose2& p, const MapView<BinaryCell>& map) const override {
    double ll = 0;
    for (int s = 0; s < 16; ++s) {
      const double a = p.theta_rad + s * (M_PI / 8), ca = std::cos(a), sa = std::sin(a);
      for (int k = -5; k <= 5; ++k) {
        const double r = 1.5 + k * kGrid.resolution();
        const BinaryCell* c = map.read(kGrid.cellOf(p.x_m + r * ca, p.y_m + r * sa));
        if (c && c->occupied()) ll -= 0.01 * k * k;
      }
    }
    return ll;
  }
  void insert(const Pose2& p, MapUpdate<BinaryCell>& map) const override {
    for (int s = 0; s < 16; ++s) {
      const double a = p.theta_rad + s * (M_PI / 8);
      map.cell(kGrid.cellOf(p.x_m + 1.5 * std::cos(a), p.y_m + 1.5 * std::sin(a))).state =
          BinaryCell::kOccupied;
    }
  }
  // As models::ThesisBinarySonarModel: inserts are recorded and applied tile by tile, and a
  // cell the particle's map already holds occupied gets no new entry.
  bool insertsDeltas() const override { return true; }
};

const GridGeometry kLaserGrid(1.0 / 35);  // 35 cells/m, as in DP-SLAM 0.1.1

class LaserLike : public SensorModel<PenetrationCell> {
 public:
  double logLikelihood(const Pose2& p, const MapView<PenetrationCell>& map) const override {
    double ll = 0;
    for (int b = 0; b < 180; ++b) {
      const double a = p.theta_rad + (b - 90) * (M_PI / 180), ca = std::cos(a), sa = std::sin(a);
      for (int k = 1; k <= 17; ++k) {
        const double r = k * kLaserGrid.resolution();
        const PenetrationCell* c = map.read(kLaserGrid.cellOf(p.x_m + r * ca, p.y_m + r * sa));
        if (c && c->d_m > 0) ll -= c->h / c->d_m * 1e-3;
      }
    }
    return ll;
  }
  void insert(const Pose2& p, MapUpdate<PenetrationCell>& map) const override {
    for (int b = 0; b < 180; ++b) {
      const double a = p.theta_rad + (b - 90) * (M_PI / 180), ca = std::cos(a), sa = std::sin(a);
      for (int k = 1; k <= 17; ++k) {
        const double r = k * kLaserGrid.resolution();
        PenetrationCell& c = map.cell(kLaserGrid.cellOf(p.x_m + r * ca, p.y_m + r * sa));
        c.d_m += static_cast<float>(kLaserGrid.resolution());
        if (k == 17) c.h += 1;
      }
    }
  }
};

// Odometry of a 20 m circle at 5 cm per step.
Pose2 circleStep() {
  return {0.05, 0, 0.05 / (20.0 / (2 * M_PI))};
}

std::size_t residentBytes() {
  std::ifstream f("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  f >> pages >> resident;
  return resident * 4096;
}

template <class Cell, class Sensor>
void stepBenchmark(benchmark::State& state, std::size_t warmup_steps) {
  FilterOptions opt;
  opt.particles = static_cast<std::size_t>(state.range(0));
  opt.resample_ess_fraction = 1.0;  // resample every step: the worst case for the tree
  opt.resampling = ResamplingScheme::kSystematic;
  ParticleFilter<Cell> pf(opt, {0, 0, 0});
  BenchMotion motion;
  Sensor sensor;
  Rng rng(1);
  for (std::size_t i = 0; i < warmup_steps; ++i) pf.processStep(circleStep(), motion, sensor, rng);
  StepStats last;
  for (auto _ : state) last = pf.processStep(circleStep(), motion, sensor, rng);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(opt.particles));
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["tree_nodes"] = static_cast<double>(last.tree_nodes);
  state.counters["map_entries"] = static_cast<double>(last.map_entries);
  state.counters["bytes_per_particle"] =
      static_cast<double>(pf.map().memoryBytes()) / static_cast<double>(opt.particles);
  state.counters["rss_MB"] = static_cast<double>(residentBytes()) / 1e6;
}

void BM_SonarStep(benchmark::State& s) {
  stepBenchmark<BinaryCell, SonarLike>(s, 20);
}
void BM_LaserStep(benchmark::State& s) {
  stepBenchmark<PenetrationCell, LaserLike>(s, 5);
}
// Flat in time: the same step after 100 and after 100,000 previous steps (1,000 particles).
void BM_SonarStepAfter(benchmark::State& s) {
  const auto warm = static_cast<std::size_t>(s.range(1));
  stepBenchmark<BinaryCell, SonarLike>(s, warm);
}

// Near the limit: a DP-map read against a read of a plain per-particle occupancy array, with
// the same access pattern (every particle reads the 16 x 11 cells of its sonar windows). The
// plain arrays are the particles' maps materialised (one byte per cell per particle).
// Both drive a 2 m circle at 1 cm cells, resampling when the ESS falls below P/2:
//  - "thin": P = 200 after 300 steps. The particles share most of their ancestry: the cells read
//    hold about 1.4 entries (a third none), and the DP map fits in the cache. Plain arrays over
//    the whole written area (230 MB in all).
//  - "crowded": P = 2,000 after 60 steps. The cells read hold about 15 entries, nearly all of
//    other particles' lines (the 10,000-particle sonar run: 124 on average, 98 % of the reads
//    finding none of their own). Plain arrays over the area the windows cover (247 MB).
// Counters: entries_per_read (entries in the cells read, on average) and found (the share of
// reads that find a value) say which of the two a number is for.
struct ReadFixture {
  std::unique_ptr<ParticleFilter<BinaryCell>> pf;
  std::vector<std::vector<CellIndex>> pattern;  // per particle
  int32_t x0 = 0, y0 = 0, w = 0, h = 0;
  std::vector<std::vector<uint8_t>> plain;  // per particle: 0 unknown, 1 free, 2 occupied
  double entries_per_read = 0, found = 0;

  ReadFixture(std::size_t particles, int steps, bool whole_area) {
    FilterOptions opt;
    opt.particles = particles;
    opt.resampling = ResamplingScheme::kSystematic;
    pf = std::make_unique<ParticleFilter<BinaryCell>>(opt, Pose2{0, 0, 0});
    BenchMotion motion;
    SonarLike sensor;
    Rng rng(7);
    const Pose2 u{0.05, 0, 0.05 / 2.0};  // 2 m radius circle
    for (int i = 0; i < steps; ++i) pf->processStep(u, motion, sensor, rng);
    pf->map().prepareReads();
    const auto& cells = pf->map().cells();
    int32_t x1 = INT32_MIN, y1 = INT32_MIN;
    x0 = y0 = INT32_MAX;
    for (const Particle& p : pf->particles()) {
      std::vector<CellIndex> pat;
      for (int s = 0; s < 16; ++s) {
        const double a = p.pose.theta_rad + s * (M_PI / 8), ca = std::cos(a), sa = std::sin(a);
        for (int k = -5; k <= 5; ++k) {
          const double r = 1.5 + k * kGrid.resolution();
          const CellIndex c = kGrid.cellOf(p.pose.x_m + r * ca, p.pose.y_m + r * sa);
          pat.push_back(c);
          x0 = std::min(x0, c.x);
          y0 = std::min(y0, c.y);
          x1 = std::max(x1, c.x + 1);
          y1 = std::max(y1, c.y + 1);
          const auto* slot = cells.find(c);
          entries_per_read += slot ? static_cast<double>(slot->entries.size()) : 0.0;
          found += pf->map().read(p.node, c) != nullptr;
        }
      }
      pattern.push_back(std::move(pat));
    }
    const double reads = static_cast<double>(particles) * 16 * 11;
    entries_per_read /= reads;
    found /= reads;
    if (whole_area) {
      x0 = cells.minX();
      y0 = cells.minY();
      x1 = cells.maxX();
      y1 = cells.maxY();
    }
    w = x1 - x0;
    h = y1 - y0;
    for (const Particle& p : pf->particles()) {
      // Only cells with entries can be known; the others stay 0 (unknown).
      std::vector<uint8_t> grid(static_cast<std::size_t>(w) * h, 0);
      cells.forEachCell([&](CellIndex c, const auto&) {
        if (c.x < x0 || c.y < y0 || c.x >= x1 || c.y >= y1) return;
        if (const BinaryCell* v = pf->map().read(p.node, c))
          grid[static_cast<std::size_t>(c.y - y0) * w + (c.x - x0)] = v->occupied() ? 2 : 1;
      });
      plain.push_back(std::move(grid));
    }
  }
  static ReadFixture& get(bool crowded) {
    static ReadFixture thin(200, 300, true);
    if (!crowded) return thin;
    static ReadFixture many(2000, 60, false);
    return many;
  }
};

// The read benchmarks' counters: reads per second, ns per read, bytes of map per particle, and
// what the cells read hold.
void reportReads(benchmark::State& state, const ReadFixture& f, std::size_t reads,
                 double bytes_per_particle) {
  state.SetItemsProcessed(static_cast<int64_t>(reads));
  state.counters["ns_per_read"] = benchmark::Counter(
      static_cast<double>(reads), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bytes_per_particle"] = bytes_per_particle;
  state.counters["entries_per_read"] = f.entries_per_read;
  state.counters["found"] = f.found;
}
double dpBytesPerParticle(const ReadFixture& f) {
  return static_cast<double>(f.pf->map().memoryBytes()) / static_cast<double>(f.pattern.size());
}

// state.range(0): 0 thin, 1 crowded.
void BM_ReadDpMap(benchmark::State& state) {
  ReadFixture& f = ReadFixture::get(state.range(0) != 0);
  const auto& map = f.pf->map();
  std::size_t reads = 0;
  for (auto _ : state) {
    int occupied = 0;
    for (std::size_t i = 0; i < f.pattern.size(); ++i) {
      const NodeMapView<BinaryCell> view(map, f.pf->particles()[i].node);  // as sensor models
      for (const CellIndex c : f.pattern[i]) {
        const BinaryCell* v = view.read(c);
        occupied += v && v->occupied();
      }
      reads += f.pattern[i].size();
    }
    benchmark::DoNotOptimize(occupied);
  }
  reportReads(state, f, reads, dpBytesPerParticle(f));
}

// The same reads as the sensor models make them: each particle's 176 cells in one readMany.
void BM_ReadDpMapBatched(benchmark::State& state) {
  ReadFixture& f = ReadFixture::get(state.range(0) != 0);
  const auto& map = f.pf->map();
  std::size_t reads = 0;
  std::vector<const BinaryCell*> values;
  for (auto _ : state) {
    int occupied = 0;
    for (std::size_t i = 0; i < f.pattern.size(); ++i) {
      const NodeMapView<BinaryCell> view(map, f.pf->particles()[i].node);
      values.resize(f.pattern[i].size());
      view.readMany(f.pattern[i].data(), f.pattern[i].size(), values.data());
      for (const BinaryCell* v : values) occupied += v && v->occupied();
      reads += f.pattern[i].size();
    }
    benchmark::DoNotOptimize(occupied);
  }
  reportReads(state, f, reads, dpBytesPerParticle(f));
}

// As the sensor models read: copies, MapView::readValues.
void BM_ReadDpMapValues(benchmark::State& state) {
  ReadFixture& f = ReadFixture::get(state.range(0) != 0);
  const auto& map = f.pf->map();
  std::size_t reads = 0;
  std::vector<BinaryCell> values;
  std::unique_ptr<bool[]> known;
  std::size_t known_size = 0;
  for (auto _ : state) {
    int occupied = 0;
    for (std::size_t i = 0; i < f.pattern.size(); ++i) {
      const std::size_t n = f.pattern[i].size();
      const NodeMapView<BinaryCell> view(map, f.pf->particles()[i].node);
      values.resize(n);
      if (known_size < n) known.reset(new bool[known_size = n]);
      view.readValues(f.pattern[i].data(), n, values.data(), known.get());
      for (std::size_t k = 0; k < n; ++k) occupied += known[k] && values[k].occupied();
      reads += n;
    }
    benchmark::DoNotOptimize(occupied);
  }
  reportReads(state, f, reads, dpBytesPerParticle(f));
}

void BM_ReadPlainArray(benchmark::State& state) {
  ReadFixture& f = ReadFixture::get(state.range(0) != 0);
  std::size_t reads = 0;
  for (auto _ : state) {
    int occupied = 0;
    for (std::size_t i = 0; i < f.pattern.size(); ++i) {
      const uint8_t* g = f.plain[i].data();
      for (const CellIndex c : f.pattern[i]) {
        const int32_t x = c.x - f.x0, y = c.y - f.y0;
        if (x >= 0 && y >= 0 && x < f.w && y < f.h)
          occupied += g[static_cast<std::size_t>(y) * f.w + x] == 2;
      }
      reads += f.pattern[i].size();
    }
    benchmark::DoNotOptimize(occupied);
  }
  reportReads(state, f, reads, static_cast<double>(f.w) * f.h);
}

}  // namespace

BENCHMARK(BM_SonarStep)->RangeMultiplier(10)->Range(100, 100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LaserStep)->RangeMultiplier(10)->Range(100, 10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SonarStepAfter)
    ->Args({200, 100})
    ->Args({200, 20000})
    ->Args({1000, 100})
    ->Args({1000, 100000})
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond);

// Arg 0: the thin fixture, 1: the crowded one (see ReadFixture). The two kinds alternate, so
// that a run of one binary compares each DP read with the plain array's of the same moment.
BENCHMARK(BM_ReadDpMap)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReadPlainArray)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReadDpMapBatched)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReadDpMapValues)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
