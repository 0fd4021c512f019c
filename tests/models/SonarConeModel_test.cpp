// The sonar cone model: the reading is the nearest stop among the cone's rays, silence is no
// evidence, the insert frees the cone's inside and stops the cone's rays at the arc as the map
// explains the reading.

#include "models/SonarConeModel.h"
#include "dpmap/DPMap.h"
#include "models/RayTrace.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace dpslam::models {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRes = 0.05;

SonarConeOptions options() {
  SonarConeOptions o;
  o.resolution_m = kRes;
  o.sigma_m = 0.05;
  o.outlier_probability = 0;
  return o;
}

// One sonar at the origin looking along +x with a 25° cone.
RangeScanData oneSonar(double range, bool no_return = false) {
  RangeScanData scan;
  scan.max_range_m = 4;
  scan.cone_aperture_rad = 25 * kPi / 180;
  scan.beams.push_back({{0, 0, 0}, range, no_return});
  return scan;
}

struct Fixture {
  dpmap::DPMap<dpmap::PenetrationCell> map;
  dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  dpmap::GridGeometry grid{kRes};
  /// Marks the cell at (x, y) as a surface: a beam crossing it stops almost surely.
  void surface(double x, double y) {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
    dpmap::PenetrationCell& c = update.cell(grid.cellOf(x, y));
    c.d_m = 0.01f;
    c.h = 10.0f;
  }
  /// Marks every cell crossed from the origin along `angle` up to `length` as seen free.
  void freeRay(double angle, double length) {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
    traceRay(grid, 0, 0, std::cos(angle), std::sin(angle), length,
             [&](dpmap::CellIndex c, double, double) {
               update.cell(c).d_m += 1.0f;
               return true;
             });
  }
  double likelihood(double range, const SonarConeOptions& o = options()) {
    map.indexWrites();
    map.prepareReads();
    const dpmap::NodeMapView<dpmap::PenetrationCell> view(map, root);
    const RangeScanData scan = oneSonar(range);
    return SonarConeModel(o, scan).readingLikelihood(0, 0, 1, 0, range, view);
  }
};

TEST(SonarConeModel, OneRayAgainstAWallGivesTheGaussianAroundIt) {
  // The axis alone (one ray): a surface cell at [1.0, 1.05) stops it; everything before it is
  // seen free. The reading's density is the Gaussian around the cell's centre.
  Fixture f;
  f.freeRay(0, 0.99);
  f.surface(1.02, 0.01);
  SonarConeOptions o = options();
  o.cone_rays = 1;
  const double norm = 1.0 / (std::sqrt(2 * kPi) * o.sigma_m);
  EXPECT_NEAR(f.likelihood(1.025, o), norm, 0.01 * norm);
  EXPECT_NEAR(f.likelihood(1.075, o), norm * std::exp(-0.5), 0.01 * norm);
  EXPECT_LT(f.likelihood(1.5, o), 1e-6 * norm);
}

TEST(SonarConeModel, TheNearestSurfaceInTheConeAnswers) {
  // A surface at 1 m on the cone's edge ray, the inside of the cone free out to 2 m on the
  // axis, with a surface there. A sonar reads the nearest: 1 m is likely, 2 m is not (an
  // average over rays would rate the two alike).
  Fixture f;
  const double edge = 12.5 * kPi / 180;
  for (int k = -6; k <= 6; ++k) f.freeRay(k * edge / 6, 1.95);
  f.surface(2.0 + 0.01, 0.01);
  f.surface(std::cos(edge) * 1.0, std::sin(edge) * 1.0);
  const double near = f.likelihood(1.0), far = f.likelihood(2.0);
  EXPECT_GT(near, 1.0);
  EXPECT_LT(far, 0.05 * near);
}

TEST(SonarConeModel, SilenceIsNoEvidence) {
  Fixture f;
  f.surface(1.02, 0.01);
  f.map.indexWrites();
  f.map.prepareReads();
  const dpmap::NodeMapView<dpmap::PenetrationCell> view(f.map, f.root);
  const RangeScanData silent = oneSonar(4.0, true);
  EXPECT_EQ(SonarConeModel(options(), silent).logLikelihood({0, 0, 0}, view), 0.0);
  EXPECT_EQ(SonarConeModel(options(), silent).logLikelihood({0.3, -0.2, 1.0}, view), 0.0);
  // Nor is free space written for it, unless asked for.
  dpmap::DPMap<dpmap::PenetrationCell> empty;
  const dpmap::NodeId root = empty.tree().addRoot({0, 0, 0});
  {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(empty, root);
    SonarConeModel(options(), silent).insert({0, 0, 0}, update);
  }
  empty.indexWrites();
  EXPECT_EQ(empty.entryCount(), 0u);
  SonarConeOptions o = options();
  o.no_return_free_m = 0.5;
  {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(empty, root);
    SonarConeModel(o, silent).insert({0, 0, 0}, update);
  }
  empty.indexWrites();
  EXPECT_GT(empty.entryCount(), 0u);
  empty.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const dpmap::PenetrationCell* v = empty.read(root, c);
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(v->h, 0.0f);
    EXPECT_LE(std::hypot((c.x + 0.5) * kRes, (c.y + 0.5) * kRes), 0.5 + 2 * kRes);
  });
}

/// Writes `times` readings of `range` from the origin along +x into the root of `map`.
void insertReadings(dpmap::DPMap<dpmap::PenetrationCell>& map, dpmap::NodeId root, double range,
                    int times, const SonarConeOptions& o = options()) {
  const RangeScanData scan = oneSonar(range);
  for (int i = 0; i < times; ++i) {
    {
      dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
      SonarConeModel(o, scan).insert({0, 0, 0}, update);
    }
    map.indexWrites();
  }
}

/// P(a ray crossing the whole cell stops in it): 1 - exp(-res h / d).
double stopAcrossCell(const dpmap::PenetrationCell& v) {
  return v.d_m > 0 ? 1.0 - std::exp(-kRes * v.h / v.d_m) : 0.0;
}

TEST(SonarConeModel, InsertFreesTheConeAndStopsItsRaysAtTheArc) {
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  const SonarConeOptions o = options();
  insertReadings(map, root, 2.0, 1);
  double h = 0;
  std::size_t arc = 0;
  map.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const dpmap::PenetrationCell* v = map.read(root, c);
    ASSERT_NE(v, nullptr);
    const double r = std::hypot((c.x + 0.5) * kRes, (c.y + 0.5) * kRes);
    const double bearing = std::atan2((c.y + 0.5) * kRes, (c.x + 0.5) * kRes);
    if (r > 0.5) {
      EXPECT_LE(std::abs(bearing), 12.5 * kPi / 180 + 0.05);  // inside the cone
    }
    EXPECT_GT(v->d_m, 0.0f);
    if (v->h > 0) {
      EXPECT_NEAR(r, 2.0, 1.5 * kRes);  // stops only on the arc
      // On a map that knows nothing, no arc cell is claimed as a surface by one reading.
      EXPECT_LT(stopAcrossCell(*v), 0.2);
      h += v->h;
      ++arc;
    } else {
      EXPECT_LT(r, 2.0 - o.free_margin_sigmas * o.sigma_m + 1.5 * kRes);  // free inside
    }
  });
  // One ray answered and stopped for sure; the others stopped as likely as unknown cells
  // stop a ray (unknown_stop_per_m over a cell: about 0.04 of a ray each).
  EXPECT_GT(h, 1.3);
  EXPECT_LT(h, 1.0 + 0.06 * static_cast<double>(arc));
  EXPECT_GE(arc, 15u);  // 25° at 2 m: 0.87 m of arc, one cell apart
}

TEST(SonarConeModel, AWallSeenSquareOnStopsEveryRayOfTheArc) {
  // The same reading again and again, as from a robot standing before a wall: every cell of
  // the arc is a surface. One stop shared over the ~20 arc cells would leave each stopping a
  // ray that crosses it with probability about 0.05, however often the wall answered.
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  insertReadings(map, root, 2.0, 30);
  std::size_t arc = 0;
  map.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const dpmap::PenetrationCell* v = map.read(root, c);
    ASSERT_NE(v, nullptr);
    if (!(v->h > 0)) return;
    ++arc;
    EXPECT_GT(stopAcrossCell(*v), 0.5) << c.x << " " << c.y;
  });
  EXPECT_GE(arc, 15u);
}

TEST(SonarConeModel, AnArcCellSeenFreeIsNotStopped) {
  // Rays crossed the arc 5° off the axis out to 3 m: that cell is free, and a reading at 2 m
  // came from the rest of the arc.
  Fixture f;
  const double a = 5 * kPi / 180;
  for (int i = 0; i < 5; ++i) f.freeRay(a, 3.0);
  const dpmap::CellIndex seen = f.grid.cellOf(2.0 * std::cos(a), 2.0 * std::sin(a));
  f.map.indexWrites();
  insertReadings(f.map, f.root, 2.0, 3);
  const dpmap::PenetrationCell* v = f.map.read(f.root, seen);
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->h, 0.0f);
}

TEST(SonarConeModel, TheMapSaysWhichArcCellAnswered) {
  // The same reading with a surface already known on the arc: it takes most of the stop.
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  const dpmap::GridGeometry grid{kRes};
  const double a = 5 * kPi / 180;
  const dpmap::CellIndex known = grid.cellOf(2.0 * std::cos(a), 2.0 * std::sin(a) + 0.001);
  {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
    update.cell(known) = {0.02f, 1.0f};
  }
  const RangeScanData scan = oneSonar(2.0);
  {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
    SonarConeModel(options(), scan).insert({0, 0, 0}, update);
  }
  map.indexWrites();
  const dpmap::PenetrationCell* v = map.read(root, known);
  ASSERT_NE(v, nullptr);
  EXPECT_GT(v->h - 1.0f, 0.5f);
}

TEST(SonarConeModel, ArcPosteriorGivesTheStopToTheSurfaceTheMapKnows) {
  // arc_posterior (the map written along a fixed path): a surface known on the arc explains
  // the reading, so it takes the whole stop and the arc's unknown cells keep their prior.
  SonarConeOptions o = options();
  o.arc_posterior = true;
  dpmap::DPMap<dpmap::PenetrationCell> map;
  const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
  const dpmap::GridGeometry grid{kRes};
  const double a = 5 * kPi / 180;
  const double at = 2.0 + kRes / 2;  // the first cell centres behind a surface at 2 m
  const dpmap::CellIndex known = grid.cellOf(at * std::cos(a), at * std::sin(a) + 0.001);
  const dpmap::CellIndex other = grid.cellOf(at * std::cos(-a), at * std::sin(-a) - 0.001);
  {
    dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(map, root);
    update.cell(known) = {0.02f, 1.0f};
  }
  insertReadings(map, root, 2.0, 1, o);
  const dpmap::PenetrationCell* k = map.read(root, known);
  const dpmap::PenetrationCell* u = map.read(root, other);
  ASSERT_NE(k, nullptr);
  ASSERT_NE(u, nullptr);
  EXPECT_GT(k->h - 1.0f, 0.5f);  // its rays' priors, up to 1: their posteriors too
  EXPECT_LT(u->h, 0.25f);        // 0.1 / (1 - 0) for each ray ending in it
  // Without a known surface, the arc's rays share it: 0.1 / (1 - 0.9^n) each, n the rays
  // (about 20 at 2 m), 2.2 in all.
  dpmap::DPMap<dpmap::PenetrationCell> fresh;
  const dpmap::NodeId r2 = fresh.tree().addRoot({0, 0, 0});
  insertReadings(fresh, r2, 2.0, 1, o);
  double h = 0;
  std::size_t arc = 0;
  fresh.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const dpmap::PenetrationCell* v = fresh.read(r2, c);
    if (v && v->h > 0) {
      h += v->h;
      ++arc;
    }
  });
  ASSERT_GE(arc, 15u);
  EXPECT_GT(h, 1.0);  // at least one of them is a surface
  EXPECT_LT(h, 3.0);
  // Seen square-on again and again, every cell of the arc becomes a surface.
  insertReadings(fresh, r2, 2.0, 30, o);
  fresh.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
    const dpmap::PenetrationCell* v = fresh.read(r2, c);
    if (v && v->h > 0) {
      EXPECT_GT(stopAcrossCell(*v), 0.5) << c.x << " " << c.y;
    }
  });
}

TEST(SonarConeModel, ArcPosteriorStopsInTheFirstCellBehindTheSurface) {
  // A surface at 1.99 m along the axis: the cell [1.95, 2.00) holds it, but its centre
  // (1.975) is in front of it; the first centre behind it is 2.025, in [2.00, 2.05). The
  // filter's update stops the ray where the range ends; the map along a fixed path puts the
  // stop in the cell that the matter behind the surface covers.
  const dpmap::GridGeometry grid{kRes};
  const dpmap::CellIndex front = grid.cellOf(1.975, 0.001), behind = grid.cellOf(2.025, 0.001);
  for (const bool posterior : {false, true}) {
    SonarConeOptions o = options();
    o.arc_posterior = posterior;
    dpmap::DPMap<dpmap::PenetrationCell> map;
    const dpmap::NodeId root = map.tree().addRoot({0, 0, 0});
    insertReadings(map, root, 1.99, 1, o);
    const dpmap::PenetrationCell* f = map.read(root, front);
    const dpmap::PenetrationCell* b = map.read(root, behind);
    const dpmap::PenetrationCell* stopped = posterior ? b : f;
    const dpmap::PenetrationCell* passed = posterior ? f : b;
    ASSERT_NE(stopped, nullptr) << posterior;
    EXPECT_GT(stopped->h, 0.0f) << posterior;
    EXPECT_TRUE(passed == nullptr || passed->h == 0.0f) << posterior;
  }
}

TEST(SonarConeModel, AReadingTheMapCallsAnOutlierIsNotWritten) {
  // A wall across the whole cone at 1 m, seen free before it. A reading of 3 m went through
  // it (crosstalk, or an echo heard past a wall met at a grazing angle): by this map it is
  // almost surely an outlier, and writing it would free the cone through the wall. A reading
  // of 1 m is written. Both whether or not the pose was weighed first (the insert then weighs
  // it itself), and every reading is written with the posterior bound at 1.
  const double edge = 12.5 * kPi / 180;
  SonarConeOptions o = options();
  o.outlier_probability = 0.05;
  for (const bool weighed_first : {false, true}) {
    for (const double range : {3.0, 1.0}) {
      for (const double bound : {o.insert_max_outlier_posterior, 1.0}) {
        Fixture f;
        for (int k = -24; k <= 24; ++k) {
          const double a = k * edge / 24;
          f.freeRay(a, 0.97);
          f.surface(1.01 * std::cos(a), 1.01 * std::sin(a));
        }
        // The reading goes into a new node (one of two children, as the filter writes).
        const dpmap::NodeId a = f.map.tree().addChild(f.root, {0, 0, 0}, 0, 1);
        const dpmap::NodeId b = f.map.tree().addChild(f.root, {0, 0, 0}, 0, 1);
        std::vector<dpmap::NodeId> leaves{a, b};
        f.map.prune({f.root}, leaves);
        const dpmap::NodeId node = leaves[0];  // prune may relabel
        f.map.indexWrites();
        f.map.prepareReads();
        // A written reading adds its one stop to the node's map.
        const auto stops = [&] {
          double h = 0;
          f.map.cells().forEachCell([&](dpmap::CellIndex c, const auto&) {
            if (const dpmap::PenetrationCell* v = f.map.read(node, c)) h += v->h;
          });
          return h;
        };
        const double before = stops();
        SonarConeOptions oo = o;
        oo.insert_max_outlier_posterior = bound;
        const RangeScanData scan = oneSonar(range);
        const SonarConeModel model(oo, scan);
        if (weighed_first) {
          const dpmap::NodeMapView<dpmap::PenetrationCell> view(f.map, node);
          model.logLikelihood({0, 0, 0}, view);
        }
        {
          dpmap::NodeMapUpdate<dpmap::PenetrationCell> update(f.map, node);
          model.insert({0, 0, 0}, update);
        }
        f.map.indexWrites();
        f.map.prepareReads();
        const bool written = stops() - before > 0.5;
        EXPECT_EQ(written, range < 2 || bound == 1.0)
            << "range " << range << " bound " << bound << " weighed first " << weighed_first;
      }
    }
  }
}

TEST(SonarConeModel, RejectsBadOptions) {
  const RangeScanData scan = oneSonar(1.0);
  for (auto bad :
       {+[](SonarConeOptions& o) { o.sigma_m = 0; }, +[](SonarConeOptions& o) { o.cone_rays = 0; },
        +[](SonarConeOptions& o) { o.outlier_probability = 1; },
        +[](SonarConeOptions& o) { o.free_margin_sigmas = -1; },
        +[](SonarConeOptions& o) { o.unknown_stop_per_m = 0; },
        +[](SonarConeOptions& o) { o.insert_max_outlier_posterior = 1.5; }}) {
    SonarConeOptions o = options();
    bad(o);
    EXPECT_THROW(SonarConeModel(o, scan), dpmap::InvalidArgument);
  }
}

}  // namespace
}  // namespace dpslam::models
