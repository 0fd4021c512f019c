#pragma once
/// Trajectory and map error metrics for `dpslam eval` (design notes §4). Pure functions: no I/O,
/// no exceptions for bad data (counts and NaNs are reported instead, the command decides what is
/// an error). Readers for the input files are in EvalIO.h and Relations.h.

#include "app/Relations.h"
#include "app/TrajectoryIO.h"
#include "dpmap/Types.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace dpslam {

/// Summary statistics of a set of non-negative errors. All values are NaN when count == 0.
/// `std` is the population standard deviation (divides by count).
struct ErrorStats {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::size_t count = 0;
  double rmse = kNaN;
  double mean = kNaN;
  double median = kNaN;
  double std = kNaN;
  double min = kNaN;
  double max = kNaN;
};

/// Statistics of `values` (the median of an even count is the mean of the two middle values).
ErrorStats computeErrorStats(std::vector<double> values);

/// One estimated pose matched with one ground-truth pose (indices into the input vectors).
struct PoseMatch {
  std::size_t est = 0;
  std::size_t gt = 0;
};

/// Matches poses by timestamp: each estimated pose takes the ground-truth pose nearest in time,
/// if it is within `tolerance_s`; when several estimated poses pick the same ground-truth pose
/// only the nearest one keeps it, so the matching is one-to-one. Inputs need not be sorted.
/// The result is sorted by estimated timestamp.
std::vector<PoseMatch> matchByTimestamp(const std::vector<StampedPose>& est,
                                        const std::vector<StampedPose>& gt, double tolerance_s);

/// Least-squares rigid 2D alignment without scale (Horn 1987 / Umeyama 1991 in the plane): the
/// transform T minimising Σ |T ⊕ src_i − dst_i|² over the positions (headings are not used).
/// Returns the identity for an empty input; requires src.size() == dst.size().
dpmap::Pose2 alignRigid2D(const std::vector<dpmap::Pose2>& src,
                          const std::vector<dpmap::Pose2>& dst);

struct AteOptions {
  double tolerance_s = 0.01;  ///< timestamp matching tolerance
  bool align = false;         ///< align est to gt with alignRigid2D before measuring
};

/// Absolute trajectory error.
struct AteResult {
  std::size_t est_poses = 0;
  std::size_t gt_poses = 0;
  std::size_t matched = 0;   ///< matched pairs (= matched est poses = matched gt poses)
  dpmap::Pose2 alignment;    ///< applied to est (identity unless AteOptions::align)
  ErrorStats translation_m;  ///< |p_gt − p_est| per matched pair
  ErrorStats rotation_deg;   ///< |wrap(θ_gt − θ_est)| per matched pair
};

AteResult computeAte(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                     const AteOptions& options);

enum class RpeDelta { Seconds, Metres };

struct RpeOptions {
  double tolerance_s = 0.01;
  RpeDelta unit = RpeDelta::Seconds;
  double delta = 1.0;  ///< step between the two poses of a pair, in `unit`
};

/// Relative pose error: for each matched pose i, j is the first later matched pose at least
/// `delta` seconds (of est time) or metres (of ground-truth path length) after it; the error is
/// E = (gt_i ⊖ gt_j) ⊖ (est_i ⊖ est_j), i.e. gt_rel.between(est_rel). Poses with no such j are
/// not used. Independent of any global alignment.
struct RpeResult {
  std::size_t matched = 0;
  std::size_t pairs = 0;
  ErrorStats translation_m;  ///< |E.xy|
  ErrorStats rotation_deg;   ///< |E.θ|
};

RpeResult computeRpe(const std::vector<StampedPose>& est, const std::vector<StampedPose>& gt,
                     const RpeOptions& options);

struct RelationsOptions {
  double tolerance_s = 0.001;  ///< relation stamps equal the scan stamps exactly
  /// Use only relations with |t2 − t1| < this; the others are counted as excluded.
  double max_relation_dt_s = std::numeric_limits<double>::infinity();
};

struct MeanStd {
  double mean = ErrorStats::kNaN;
  double std = ErrorStats::kNaN;  ///< population standard deviation
};

/// The metric of Kümmerle et al. 2009: for every relation (t1, t2, δ*) with both stamps in the
/// trajectory, δ = est(t1) ⊖ est(t2) (i.e. est(t1).between(est(t2))) and the error is
/// δ* ⊖ δ; its translation norm and absolute angle are averaged, as are their squares.
struct RelationsResult {
  std::size_t relations = 0;    ///< in the file
  std::size_t excluded_dt = 0;  ///< |t2 − t1| >= max_relation_dt_s (not looked up)
  std::size_t unmatched = 0;    ///< t1 or t2 not within tolerance of a trajectory stamp
  std::size_t used = 0;
  MeanStd translation_m;
  MeanStd translation_sq_m2;
  MeanStd rotation_deg;
  MeanStd rotation_sq_deg2;
  double max_translation_m = ErrorStats::kNaN;
  double max_rotation_deg = ErrorStats::kNaN;
  /// Index (into the relations) of the first unmatched relation, or SIZE_MAX.
  std::size_t first_unmatched = static_cast<std::size_t>(-1);
};

RelationsResult computeRelationsError(const std::vector<StampedPose>& traj,
                                      const std::vector<Relation>& relations,
                                      const RelationsOptions& options);

/// State of a map cell as rendered in a PNG.
enum class CellState : uint8_t { Unknown, Free, Occupied };

/// Gray level → state: dark (< 100) occupied, light (> 200) free, in between unknown.
inline CellState classifyGray(uint8_t v) {
  return v < 100 ? CellState::Occupied : v > 200 ? CellState::Free : CellState::Unknown;
}

/// A map image placed in the world: pixel (col, row) covers
/// x ∈ origin_x_m + [col, col+1)·res, y ∈ origin_y_m + [height−row−1, height−row)·res
/// (row 0 is the top row of the PNG; the origin is the lower-left corner of the image).
struct OccupancyImage {
  int width = 0;
  int height = 0;
  double resolution_m = 1.0;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  std::vector<CellState> cells;  ///< row-major, width * height

  /// The index of cell (col, row) in `cells` and in masks of the same shape (inside only).
  std::size_t index(int col, int row) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(col);
  }
  CellState at(int col, int row) const {
    if (col < 0 || row < 0 || col >= width || row >= height) return CellState::Unknown;
    return cells[index(col, row)];
  }
};

/// Map quality against a ground-truth map. Every ground-truth cell is compared with the
/// estimated cell containing its centre (outside the estimated image: unknown).
struct MapScore {
  std::size_t gt_cells = 0;
  std::size_t gt_known = 0;
  std::size_t est_known = 0;  ///< at ground-truth cell centres
  std::size_t known_both = 0;
  std::size_t agree = 0;                ///< known in both, same state
  double agreement = ErrorStats::kNaN;  ///< agree / known_both
  // Confusion of "occupied" over the cells known in both.
  std::size_t true_occupied = 0;        ///< gt occupied, est occupied
  std::size_t false_occupied = 0;       ///< gt free, est occupied
  std::size_t missed_occupied = 0;      ///< gt occupied, est free
  std::size_t true_free = 0;            ///< gt free, est free
  double precision = ErrorStats::kNaN;  ///< true / (true + false) occupied
  double recall = ErrorStats::kNaN;     ///< true / (true + missed) occupied
  /// Walls: occupied ground-truth cells with a free 4-neighbour; with the free space reachable
  /// from the start given, only those with a 4-neighbour in it (the faces the robot could see,
  /// not the far side of a building's outer wall). Recovered: the estimated map has an
  /// occupied cell within one of its cells (3×3 block) of the wall cell's centre.
  bool walls_facing_start = false;
  /// With the cells in view given (wallsInView), only the walls among them: a run that saw
  /// part of a world is scored on that part.
  bool walls_in_view = false;
  std::size_t walls = 0;
  std::size_t walls_recovered = 0;
  double wall_recovery = ErrorStats::kNaN;  ///< walls_recovered / walls
};

/// The ground truth's free cells (row-major, 1 = reachable) connected by 4-neighbours to the
/// cell of the world point `x_m, y_m`; empty when that cell is not free.
std::vector<uint8_t> reachableFree(const OccupancyImage& gt, double x_m, double y_m);

/// The ground truth's occupied cells (row-major, 1 = in view) that a sensor of `range_m` at
/// one of `poses` (world frame, every direction) sees first along a straight line through
/// free cells: the walls a run along that path could have mapped.
std::vector<uint8_t> wallsInView(const OccupancyImage& gt, const std::vector<dpmap::Pose2>& poses,
                                 double range_m);

/// `reach`: reachableFree() from the robot's start, or empty (walls: every occupied cell with
/// a free 4-neighbour). `in_view`: wallsInView(), or empty (no restriction).
MapScore compareMaps(const OccupancyImage& est, const OccupancyImage& gt,
                     const std::vector<uint8_t>& reach = {},
                     const std::vector<uint8_t>& in_view = {});

/// Free space the estimated map claims where the robot could not have seen any: its free cells
/// whose centre lies in an occupied ground-truth cell, outside the ground-truth image, or in
/// ground-truth free space not connected (4-neighbours) to the cell of `start_x_m, start_y_m`
/// (the robot's start, in the world frame). A sonar map that "sees through" walls scores high.
struct FreeOutsideScore {
  std::size_t est_free = 0;         ///< free cells of the estimated map
  std::size_t outside = 0;          ///< of those, outside the reachable ground-truth free space
  bool start_free = false;          ///< the start lies in a free ground-truth cell
  double share = ErrorStats::kNaN;  ///< outside / est_free (NaN: no free cell or start not free)
};

FreeOutsideScore freeSpaceOutside(const OccupancyImage& est, const OccupancyImage& gt,
                                  double start_x_m, double start_y_m);

}  // namespace dpslam
