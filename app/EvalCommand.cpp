// `dpslam eval`: scores an estimated trajectory against a ground-truth trajectory (ATE, RPE) or
// against benchmark relations (Kümmerle et al. 2009), the loop closure of a log that returns to
// its start (app/LoopClosure.h), and a map PNG against a ground-truth map.
// Prints a table on stdout and optionally writes the same numbers as JSON.

#include "app/Commands.h"
#include "app/Config.h"
#include "app/EvalIO.h"
#include "app/EvalMetrics.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/LogReader.h"
#include "app/LoopClosure.h"
#include "app/Relations.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <utility>

namespace dpslam {
namespace {

constexpr double kRadToDeg = 57.295779513082320876798;  // 180 / pi

const char* const kHelp =
    R"(usage: dpslam eval [options]

Scores a SLAM result against ground truth. Give at least one of:
  --traj EST.tum --gt GT                absolute and relative trajectory error
  --traj EST.tum --relations F.relations
                                        Kuemmerle et al. 2009 relation error
  --traj EST.tum --loop-log LOG        loop closure, for a log that ends where
                                        it started and has no ground truth
  --map MAP.png --gt-map WORLD.png      occupancy map quality
(--gt, --relations and --loop-log may be given together). A trajectory file is read in
the format its column count tells, and the output names it:
  8 columns  TUM 't x y z qx qy qz qw' (heading = yaw of the quaternion; what
             dpslam writes)
  4 columns  MRPT 't x y phi' (MRPT's ground truth, e.g. the simulator's
             *.rawlog.GT.txt; t in UNIX seconds, phi in radians)
  7 columns  MRPT 't x y z yaw pitch roll' (CPose3DInterpolator text)
'#' and '%' start comments; '.gz' files are read transparently. Results are
printed as a table; --json writes them as JSON too.

trajectory options:
  --traj FILE            estimated trajectory (TUM or MRPT text)
  --gt FILE              ground-truth trajectory (TUM or MRPT text)
  --tolerance-s S        timestamp matching tolerance in seconds: poses match
                         their nearest neighbour in time if within S
                         (default 0.01 with --gt, 0.001 with --relations)
  --align                align the estimate to the ground truth first (least
                         squares rigid 2D, no scale) for the ATE; off by
                         default since both start at the same frame
  --rpe-delta-s S        RPE over pose pairs S seconds apart (default 1)
  --rpe-delta-m M        RPE over pose pairs M metres of ground-truth path
                         apart (instead of --rpe-delta-s)

relation options:
  --relations FILE       relations 't1 t2 x y z roll pitch yaw' (true pose at
                         t2 in the frame of the pose at t1)
  --max-relation-dt S    use only relations with |t2 - t1| < S seconds (the
                         others are counted as excluded)

loop-closure options (app/LoopClosure.h; one pose of --traj per log step):
  --loop-log FILE        the laser log the trajectory was estimated from (any
                         format dpslam reads); the score is the fraction of
                         the late steps' laser endpoints, placed along the
                         trajectory, that fall within one 5 cm cell of an
                         endpoint of the early steps (the log's own odometry
                         is scored alongside for reference)
  --loop-early N         the early steps: the first N (default 50)
  --loop-late N          the late steps: the last N (default 25)

map options (pixels: < 100 occupied, > 200 free, otherwise unknown):
  --map FILE             estimated map PNG
  --gt-map FILE          ground-truth map PNG
  --resolution M         metres per pixel of both images
  --map-resolution M     metres per pixel of --map (overrides --resolution)
  --gt-resolution M      metres per pixel of --gt-map (overrides --resolution)
  --map-origin X Y       world position (m) of the lower-left corner of --map
  --gt-origin X Y        world position (m) of the lower-left corner of
                         --gt-map (both default 0 0; without any resolution
                         the images are compared pixel by pixel)
  --gt-start X Y         the robot's start (m, world frame): walls are then the
                         faces of the free space reachable from it (not the far
                         side of an outer wall), and the map's free cells outside
                         that space are counted
  --view-path GT.tum     with --view-range M: the walls are only those a sensor
  --view-range M         of range M on that path (the ground truth of the part
                         of the log that was run) saw first along a straight line

output:
  --json FILE            also write the results as JSON (atomically)
  --help                 this text
)";

struct EvalArgs {
  std::string traj, gt, relations, loop_log, map, gt_map, json, view_path;
  std::optional<std::size_t> loop_early, loop_late;
  bool align = false;
  std::optional<double> tolerance_s, rpe_delta_s, rpe_delta_m, max_relation_dt_s;
  std::optional<double> resolution_m, map_resolution_m, gt_resolution_m, view_range_m;
  std::optional<std::pair<double, double>> map_origin_m, gt_origin_m, gt_start_m;
};

double parseNumber(const std::string& option, const std::string& text) {
  const char* s = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(v) || errno == ERANGE)
    throw UserError(option + ": '" + text + "' is not a finite number");
  return v;
}

std::size_t stepCount(const std::string& option, const std::string& text) {
  const double v = parseNumber(option, text);
  if (!(v >= 1) || v != std::floor(v) || v > 1e9)
    throw UserError(option + ": '" + text + "' is not a positive whole number of steps");
  return static_cast<std::size_t>(v);
}

double requirePositive(const std::string& option, double v) {
  if (!(v > 0)) throw UserError(option + ": must be > 0, got " + Json::number(v));
  return v;
}

EvalArgs parseArgs(const Args& args, bool& help) {
  EvalArgs a;
  help = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string opt = args[i];
    std::optional<std::string> inline_value;
    if (opt.rfind("--", 0) == 0) {
      const auto eq = opt.find('=');
      if (eq != std::string::npos) {
        inline_value = opt.substr(eq + 1);
        opt = opt.substr(0, eq);
      }
    }
    const auto value = [&](const char* what) -> std::string {
      if (inline_value) return *inline_value;
      if (i + 1 >= args.size()) throw UserError(opt + ": missing value (" + what + ")");
      return args[++i];
    };
    const auto number = [&](const char* what) { return parseNumber(opt, value(what)); };
    const auto point = [&]() {
      if (inline_value) throw UserError(opt + ": expects two values X Y, not '=' syntax");
      if (i + 2 >= args.size()) throw UserError(opt + ": missing value (X Y in metres)");
      const double x = parseNumber(opt, args[++i]);
      const double y = parseNumber(opt, args[++i]);
      return std::make_pair(x, y);
    };
    if (opt == "--help" || opt == "-h") {
      help = true;
    } else if (opt == "--traj") {
      a.traj = value("a TUM file");
    } else if (opt == "--gt") {
      a.gt = value("a TUM file");
    } else if (opt == "--relations") {
      a.relations = value("a .relations file");
    } else if (opt == "--loop-log") {
      a.loop_log = value("a laser log");
    } else if (opt == "--loop-early") {
      a.loop_early = stepCount(opt, value("steps"));
    } else if (opt == "--loop-late") {
      a.loop_late = stepCount(opt, value("steps"));
    } else if (opt == "--map") {
      a.map = value("a PNG file");
    } else if (opt == "--gt-map") {
      a.gt_map = value("a PNG file");
    } else if (opt == "--json") {
      a.json = value("an output file");
    } else if (opt == "--align") {
      if (inline_value) throw UserError(opt + ": takes no value");
      a.align = true;
    } else if (opt == "--tolerance-s") {
      a.tolerance_s = number("seconds");
      if (!(*a.tolerance_s >= 0)) throw UserError(opt + ": must be >= 0");
    } else if (opt == "--rpe-delta-s") {
      a.rpe_delta_s = requirePositive(opt, number("seconds"));
    } else if (opt == "--rpe-delta-m") {
      a.rpe_delta_m = requirePositive(opt, number("metres"));
    } else if (opt == "--max-relation-dt") {
      a.max_relation_dt_s = requirePositive(opt, number("seconds"));
    } else if (opt == "--resolution") {
      a.resolution_m = requirePositive(opt, number("metres per pixel"));
    } else if (opt == "--map-resolution") {
      a.map_resolution_m = requirePositive(opt, number("metres per pixel"));
    } else if (opt == "--gt-resolution") {
      a.gt_resolution_m = requirePositive(opt, number("metres per pixel"));
    } else if (opt == "--map-origin") {
      a.map_origin_m = point();
    } else if (opt == "--gt-origin") {
      a.gt_origin_m = point();
    } else if (opt == "--gt-start") {
      a.gt_start_m = point();
    } else if (opt == "--view-path") {
      a.view_path = value("a TUM file");
    } else if (opt == "--view-range") {
      a.view_range_m = requirePositive(opt, number("metres"));
    } else if (opt.rfind("-", 0) == 0) {
      throw UserError("unknown option '" + opt + "' (see 'dpslam eval --help')");
    } else {
      throw UserError("unexpected argument '" + opt + "' (see 'dpslam eval --help')");
    }
  }
  if (help) return a;

  const bool traj_mode = !a.gt.empty() || !a.relations.empty() || !a.loop_log.empty();
  const bool map_mode = !a.map.empty() || !a.gt_map.empty();
  if (!traj_mode && !map_mode && a.traj.empty())
    throw UserError(
        "nothing to evaluate: give --traj with --gt, --relations and/or --loop-log, or --map "
        "with --gt-map (see 'dpslam eval --help')");
  if (!a.traj.empty() && !traj_mode)
    throw UserError("--traj needs --gt, --relations or --loop-log");
  if (traj_mode && a.traj.empty()) throw UserError("--gt, --relations and --loop-log need --traj");
  if (a.loop_log.empty() && (a.loop_early || a.loop_late))
    throw UserError("--loop-early and --loop-late need --loop-log");
  if (map_mode && (a.map.empty() || a.gt_map.empty()))
    throw UserError("--map and --gt-map must be given together");
  if (a.gt.empty() && (a.align || a.rpe_delta_s || a.rpe_delta_m))
    throw UserError("--align, --rpe-delta-s and --rpe-delta-m need --gt");
  if (a.rpe_delta_s && a.rpe_delta_m)
    throw UserError("give either --rpe-delta-s or --rpe-delta-m, not both");
  if (a.relations.empty() && a.max_relation_dt_s)
    throw UserError("--max-relation-dt needs --relations");
  if (!map_mode && (a.resolution_m || a.map_resolution_m || a.gt_resolution_m || a.map_origin_m ||
                    a.gt_origin_m || a.gt_start_m || !a.view_path.empty() || a.view_range_m))
    throw UserError(
        "--resolution, --map-resolution, --gt-resolution, the origins, --gt-start, --view-path "
        "and --view-range need --map");
  if (a.view_path.empty() != !a.view_range_m)
    throw UserError("--view-path and --view-range must be given together");
  if (map_mode && (a.map_origin_m || a.gt_origin_m) &&
      !(a.resolution_m || (a.map_resolution_m && a.gt_resolution_m)))
    throw UserError("--map-origin/--gt-origin need the resolution of both images (--resolution)");
  if (map_mode && !a.resolution_m &&
      (a.map_resolution_m.has_value() != a.gt_resolution_m.has_value()))
    throw UserError(
        "give the resolution of both images (--resolution, or both "
        "--map-resolution and --gt-resolution)");
  return a;
}

// ---- output helpers -------------------------------------------------------------------------

std::string fmt(double v, const char* f = "%.6f") {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

Json toJson(const ErrorStats& s) {
  return Json::object()
      .set("count", s.count)
      .set("rmse", s.rmse)
      .set("mean", s.mean)
      .set("median", s.median)
      .set("std", s.std)
      .set("min", s.min)
      .set("max", s.max);
}

Json toJson(const MeanStd& m) {
  return Json::object().set("mean", m.mean).set("std", m.std);
}

Json toJson(const dpmap::Pose2& p) {
  return Json::object().set("x_m", p.x_m).set("y_m", p.y_m).set("theta_rad", p.theta_rad);
}

void printStatsHeader() {
  std::printf("  %-24s %7s %10s %10s %10s %10s %10s %10s\n", "", "count", "rmse", "mean", "median",
              "std", "min", "max");
}

void printStatsRow(const char* name, const ErrorStats& s) {
  std::printf("  %-24s %7zu %10s %10s %10s %10s %10s %10s\n", name, s.count, fmt(s.rmse).c_str(),
              fmt(s.mean).c_str(), fmt(s.median).c_str(), fmt(s.std).c_str(), fmt(s.min).c_str(),
              fmt(s.max).c_str());
}

std::string stampRange(const std::vector<StampedPose>& p) {
  return fmt(p.front().t_s, "%.6f") + " .. " + fmt(p.back().t_s, "%.6f");
}

// ---- the three evaluations ------------------------------------------------------------------

Json evalTrajectory(const EvalArgs& a, const TrajectoryFile& est_file) {
  const std::vector<StampedPose>& est = est_file.poses;
  const TrajectoryFile gt_file = readTrajectoryFile(a.gt);
  const std::vector<StampedPose>& gt = gt_file.poses;
  AteOptions ate_opt;
  ate_opt.tolerance_s = a.tolerance_s.value_or(0.01);
  ate_opt.align = a.align;
  const AteResult ate = computeAte(est, gt, ate_opt);
  if (ate.matched == 0)
    throw UserError(a.traj + ": none of its " + std::to_string(est.size()) +
                    " poses matches a pose of " + a.gt + " within " +
                    Json::number(ate_opt.tolerance_s) + " s (stamps " + stampRange(est) + " vs " +
                    stampRange(gt) + ")");
  RpeOptions rpe_opt;
  rpe_opt.tolerance_s = ate_opt.tolerance_s;
  if (a.rpe_delta_m) {
    rpe_opt.unit = RpeDelta::Metres;
    rpe_opt.delta = *a.rpe_delta_m;
  } else {
    rpe_opt.unit = RpeDelta::Seconds;
    rpe_opt.delta = a.rpe_delta_s.value_or(1.0);
  }
  const RpeResult rpe = computeRpe(est, gt, rpe_opt);
  const char* unit = rpe_opt.unit == RpeDelta::Metres ? "m" : "s";

  std::printf("trajectory %s (%zu poses, %s) vs ground truth %s (%zu poses, %s)\n", a.traj.c_str(),
              est.size(), describeTrajectoryFormat(est_file.format), a.gt.c_str(), gt.size(),
              describeTrajectoryFormat(gt_file.format));
  std::printf("  matched %zu estimated / %zu ground-truth poses within %s s; alignment: %s\n",
              ate.matched, ate.matched, Json::number(ate_opt.tolerance_s).c_str(),
              a.align ? ("x " + fmt(ate.alignment.x_m) + " m, y " + fmt(ate.alignment.y_m) +
                         " m, theta " + fmt(ate.alignment.theta_rad * kRadToDeg) + " deg")
                            .c_str()
                      : "none");
  printStatsHeader();
  printStatsRow("ATE translation [m]", ate.translation_m);
  printStatsRow("ATE rotation [deg]", ate.rotation_deg);
  const std::string rt = "RPE translation [m]", rr = "RPE rotation [deg]";
  printStatsRow(rt.c_str(), rpe.translation_m);
  printStatsRow(rr.c_str(), rpe.rotation_deg);
  std::printf("  RPE over pose pairs %s %s apart: %zu pairs%s\n",
              Json::number(rpe_opt.delta).c_str(), unit, rpe.pairs,
              rpe.pairs ? "" : " (trajectory shorter than the RPE step)");

  Json j = Json::object();
  j.set("gt", a.gt)
      .set("gt_format", describeTrajectoryFormat(gt_file.format))
      .set("tolerance_s", ate_opt.tolerance_s)
      .set("est_poses", est.size())
      .set("gt_poses", gt.size())
      .set("matched_est", ate.matched)
      .set("matched_gt", ate.matched)
      .set("aligned", a.align)
      .set("alignment", toJson(ate.alignment));
  j["ate"]
      .set("translation_m", toJson(ate.translation_m))
      .set("rotation_deg", toJson(ate.rotation_deg));
  j["rpe"]
      .set("delta", rpe_opt.delta)
      .set("delta_unit", unit)
      .set("pairs", rpe.pairs)
      .set("translation_m", toJson(rpe.translation_m))
      .set("rotation_deg", toJson(rpe.rotation_deg));
  return j;
}

Json evalRelations(const EvalArgs& a, const TrajectoryFile& est_file) {
  const std::vector<StampedPose>& est = est_file.poses;
  const auto rels = readRelations(a.relations);
  RelationsOptions opt;
  opt.tolerance_s = a.tolerance_s.value_or(0.001);
  if (a.max_relation_dt_s) opt.max_relation_dt_s = *a.max_relation_dt_s;
  const RelationsResult r = computeRelationsError(est, rels, opt);
  if (r.used == 0) {
    if (r.unmatched == 0)
      throw UserError(a.relations + ": all " + std::to_string(r.relations) +
                      " relations span --max-relation-dt " + Json::number(opt.max_relation_dt_s) +
                      " s or more");
    const Relation& f = rels[r.first_unmatched];
    throw UserError(a.relations + ": none of the " + std::to_string(r.unmatched) +
                    " relations matches poses of " + a.traj + " within " +
                    Json::number(opt.tolerance_s) + " s (first: line " + std::to_string(f.line) +
                    ", t1 " + fmt(f.t1_s) + ", t2 " + fmt(f.t2_s) + "; trajectory stamps " +
                    stampRange(est) + ")");
  }
  std::printf(
      "trajectory %s (%zu poses, %s) vs relations %s: %zu relations, %zu used, %zu "
      "unmatched (tolerance %s s)",
      a.traj.c_str(), est.size(), describeTrajectoryFormat(est_file.format), a.relations.c_str(),
      r.relations, r.used, r.unmatched, Json::number(opt.tolerance_s).c_str());
  if (a.max_relation_dt_s)
    std::printf(", %zu excluded (|t2 - t1| >= %s s)", r.excluded_dt,
                Json::number(*a.max_relation_dt_s).c_str());
  std::printf("\n");
  if (r.unmatched) {
    const Relation& f = rels[r.first_unmatched];
    std::printf("  warning: %zu relations have a stamp not in %s (first: line %zu)\n", r.unmatched,
                a.traj.c_str(), f.line);
  }
  std::printf("  %-24s %12s %12s %12s\n", "", "mean", "std", "max");
  std::printf("  %-24s %12s %12s %12s\n", "translation [m]", fmt(r.translation_m.mean).c_str(),
              fmt(r.translation_m.std).c_str(), fmt(r.max_translation_m).c_str());
  std::printf("  %-24s %12s %12s\n", "translation^2 [m^2]", fmt(r.translation_sq_m2.mean).c_str(),
              fmt(r.translation_sq_m2.std).c_str());
  std::printf("  %-24s %12s %12s %12s\n", "rotation [deg]", fmt(r.rotation_deg.mean).c_str(),
              fmt(r.rotation_deg.std).c_str(), fmt(r.max_rotation_deg).c_str());
  std::printf("  %-24s %12s %12s\n", "rotation^2 [deg^2]", fmt(r.rotation_sq_deg2.mean).c_str(),
              fmt(r.rotation_sq_deg2.std).c_str());

  Json j = Json::object();
  j.set("file", a.relations)
      .set("tolerance_s", opt.tolerance_s)
      .set("max_relation_dt_s", a.max_relation_dt_s ? Json(*a.max_relation_dt_s) : Json())
      .set("relations", r.relations)
      .set("used", r.used)
      .set("unmatched", r.unmatched)
      .set("excluded_dt", r.excluded_dt)
      .set("translation_m", toJson(r.translation_m))
      .set("translation_sq_m2", toJson(r.translation_sq_m2))
      .set("rotation_deg", toJson(r.rotation_deg))
      .set("rotation_sq_deg2", toJson(r.rotation_sq_deg2))
      .set("max_translation_m", r.max_translation_m)
      .set("max_rotation_deg", r.max_rotation_deg);
  return j;
}

Json evalLoopClosure(const EvalArgs& a, const TrajectoryFile& est_file) {
  const Log log = readLog(a.loop_log, "auto", LogReadOptions{});
  const std::size_t n = log.steps.size();
  if (est_file.poses.size() != n)
    throw UserError(a.traj + ": " + std::to_string(est_file.poses.size()) + " poses, but " +
                    a.loop_log + " has " + std::to_string(n) +
                    " steps (--loop-log needs one pose per step)");
  const std::size_t early = a.loop_early.value_or(50), late = a.loop_late.value_or(25);
  if (early + late > n)
    throw UserError("--loop-early " + std::to_string(early) + " + --loop-late " +
                    std::to_string(late) + " exceed the " + std::to_string(n) + " steps of " +
                    a.loop_log);
  const std::vector<dpmap::Pose2> est = posesOf(est_file.poses);
  std::vector<dpmap::Pose2> odom;
  for (const LogStep& st : log.steps) odom.push_back(st.odometry);
  // Returns at or beyond the log's own maximum range are never used (LoopClosure.cpp).
  constexpr double kAnyRange = std::numeric_limits<double>::infinity();
  constexpr double kCellM = 0.05;
  const auto score = [&](const std::vector<dpmap::Pose2>& poses) {
    return scanAgreement(log, poses, 0, early, n - late, n, kAnyRange, kCellM, 1);
  };
  const ScanAgreement s = score(est), o = score(odom);
  std::printf(
      "loop closure of %s on %s: endpoints of the last %zu steps within one %s m cell of "
      "those of the first %zu\n",
      a.traj.c_str(), a.loop_log.c_str(), late, Json::number(kCellM).c_str(), early);
  std::printf("  %-24s %10s %10s %10s\n", "", "agreeing", "endpoints", "fraction");
  std::printf("  %-24s %10zu %10zu %10s\n", "trajectory", s.agreeing, s.endpoints,
              fmt(s.fraction(), "%.4f").c_str());
  std::printf("  %-24s %10zu %10zu %10s\n", "odometry", o.agreeing, o.endpoints,
              fmt(o.fraction(), "%.4f").c_str());
  const auto agreementJson = [](const ScanAgreement& x) {
    return Json::object()
        .set("agreeing", x.agreeing)
        .set("endpoints", x.endpoints)
        .set("fraction", x.fraction());
  };
  Json j = Json::object();
  j.set("log", a.loop_log)
      .set("early_steps", early)
      .set("late_steps", late)
      .set("cell_m", kCellM)
      .set("trajectory", agreementJson(s))
      .set("odometry", agreementJson(o));
  return j;
}

Json evalMap(const EvalArgs& a) {
  // Without any resolution both images are taken as the same pixel grid (unit cells).
  const double map_res = a.map_resolution_m.value_or(a.resolution_m.value_or(1.0));
  const double gt_res = a.gt_resolution_m.value_or(a.resolution_m.value_or(1.0));
  const auto mo = a.map_origin_m.value_or(std::make_pair(0.0, 0.0));
  const auto go = a.gt_origin_m.value_or(std::make_pair(0.0, 0.0));
  const OccupancyImage est = readOccupancyPng(a.map, map_res, mo.first, mo.second);
  const OccupancyImage gt = readOccupancyPng(a.gt_map, gt_res, go.first, go.second);
  const std::vector<uint8_t> reach =
      a.gt_start_m ? reachableFree(gt, a.gt_start_m->first, a.gt_start_m->second)
                   : std::vector<uint8_t>{};
  if (a.gt_start_m && reach.empty())
    throw UserError("--gt-start " + Json::number(a.gt_start_m->first) + " " +
                    Json::number(a.gt_start_m->second) + ": not a free cell of " + a.gt_map);
  std::vector<uint8_t> in_view;
  if (a.view_range_m)
    in_view = wallsInView(gt, posesOf(readTrajectoryFile(a.view_path).poses), *a.view_range_m);
  const MapScore s = compareMaps(est, gt, reach, in_view);
  std::printf("map %s (%dx%d) vs ground truth %s (%dx%d)\n", a.map.c_str(), est.width, est.height,
              a.gt_map.c_str(), gt.width, gt.height);
  std::printf("  cells known in both      %zu of %zu (gt known %zu, map known %zu)\n", s.known_both,
              s.gt_cells, s.gt_known, s.est_known);
  std::printf("  occupied/free agreement  %s\n", fmt(s.agreement).c_str());
  std::printf("  occupied precision       %s (%zu of %zu)\n", fmt(s.precision).c_str(),
              s.true_occupied, s.true_occupied + s.false_occupied);
  std::printf("  occupied recall          %s (%zu of %zu)\n", fmt(s.recall).c_str(),
              s.true_occupied, s.true_occupied + s.missed_occupied);
  std::printf("  walls recovered (1 cell) %s (%zu of %zu%s)\n", fmt(s.wall_recovery).c_str(),
              s.walls_recovered, s.walls,
              s.walls_in_view        ? " in view of the path"
              : s.walls_facing_start ? " facing the start's space"
                                     : "");
  FreeOutsideScore outside;
  if (a.gt_start_m) {
    outside = freeSpaceOutside(est, gt, a.gt_start_m->first, a.gt_start_m->second);
    std::printf("  free outside the walls   %s (%zu of %zu free cells)\n",
                fmt(outside.share).c_str(), outside.outside, outside.est_free);
  }

  Json j = Json::object();
  j.set("map", a.map)
      .set("gt_map", a.gt_map)
      .set("map_resolution_m", a.map_resolution_m || a.resolution_m ? Json(map_res) : Json())
      .set("gt_resolution_m", a.gt_resolution_m || a.resolution_m ? Json(gt_res) : Json())
      .set("map_origin_m", Json::array({mo.first, mo.second}))
      .set("gt_origin_m", Json::array({go.first, go.second}))
      .set("gt_cells", s.gt_cells)
      .set("gt_known", s.gt_known)
      .set("map_known", s.est_known)
      .set("known_both", s.known_both)
      .set("agree", s.agree)
      .set("agreement", s.agreement)
      .set("true_occupied", s.true_occupied)
      .set("false_occupied", s.false_occupied)
      .set("missed_occupied", s.missed_occupied)
      .set("true_free", s.true_free)
      .set("precision", s.precision)
      .set("recall", s.recall)
      .set("walls", s.walls)
      .set("walls_recovered", s.walls_recovered)
      .set("wall_recovery", s.wall_recovery)
      .set("walls_facing_start", s.walls_facing_start)
      .set("walls_in_view", s.walls_in_view);
  if (a.gt_start_m)
    j.set("gt_start_m", Json::array({a.gt_start_m->first, a.gt_start_m->second}))
        .set("free_outside", outside.outside)
        .set("free_outside_share", outside.share);
  return j;
}

}  // namespace

int evalCommand(const Args& args) {
  bool help = false;
  const EvalArgs a = parseArgs(args, help);
  if (help) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  Json report = Json::object();
  report.set("command", "eval");
  if (!a.traj.empty()) {
    const TrajectoryFile est = readTrajectoryFile(a.traj);
    report.set("trajectory", a.traj)
        .set("trajectory_format", describeTrajectoryFormat(est.format))
        .set("trajectory_poses", est.poses.size());
    Json traj_report, rel_report, loop_report;
    if (!a.gt.empty()) traj_report = evalTrajectory(a, est);
    if (!a.relations.empty()) {
      if (!a.gt.empty()) std::printf("\n");
      rel_report = evalRelations(a, est);
    }
    if (!a.loop_log.empty()) {
      if (!a.gt.empty() || !a.relations.empty()) std::printf("\n");
      loop_report = evalLoopClosure(a, est);
    }
    if (!traj_report.isNull()) report.set("ground_truth", std::move(traj_report));
    if (!rel_report.isNull()) report.set("relations", std::move(rel_report));
    if (!loop_report.isNull()) report.set("loop_closure", std::move(loop_report));
  }
  if (!a.map.empty()) {
    if (!a.traj.empty()) std::printf("\n");
    report.set("map", evalMap(a));
  }
  if (!a.json.empty()) writeFileAtomic(a.json, report.dump(2));
  std::fflush(stdout);
  return 0;
}

}  // namespace dpslam
