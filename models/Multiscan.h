#pragma once
/// Multiscans and their correlative match (Beevers & Huang 2006; Olson 2009): the readings of a
/// stretch of path placed by the path, so that a sparse sensor's readings become enough to
/// match, and the search for the pose of one multiscan inside another's likelihood field. Used
/// by the loop closure (PathLoopClosure.h).

#include "dpmap/Types.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace dpslam::models {

using MultiscanPoints = std::vector<Eigen::Vector2f>;

/// Distance along the path at each step.
std::vector<double> arcLengths(const std::vector<dpmap::Pose2>& path);

/// The steps that are keyframes: the first, then one every `spacing` along the path.
std::vector<std::size_t> keyframeSteps(const std::vector<double>& arc, double spacing);

/// The readings of the steps within `half` of step s along the path, placed by the path in
/// step s's frame, one per cell of size `cell` (a multiscan).
MultiscanPoints multiscan(const std::vector<dpmap::Pose2>& path,
                          const std::vector<MultiscanPoints>& points,
                          const std::vector<double>& arc, std::size_t s, double half, double cell);

/// A likelihood field over a keyframe's multiscan: at each cell, how well a reading there
/// matches the nearest reading of the multiscan, exp(-d² / 2σ²); and a coarse copy holding
/// the largest value of each block, for the first pass of the search.
class MatchField {
 public:
  MatchField(const MultiscanPoints& pts, double cell, double sigma);
  /// Mean match of `pts` rotated by (c, s) and moved by (tx, ty).
  double score(const MultiscanPoints& pts, float c, float s, float tx, float ty, bool coarse) const;

 private:
  double cell_;
  float x0_ = 0, y0_ = 0;
  int nx_ = 0, ny_ = 0, cnx_ = 0, cny_ = 0;
  std::vector<float> fine_, coarse_;
};

struct Match {
  dpmap::Pose2 pose;  ///< the newer keyframe in the older one's frame
  double score = 0;
  /// The best coarse match away from the best one (farther than kDistinctM): a match is only
  /// as good as its margin over it.
  double rival_score = 0;
  double coarse_score = 0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

/// Correlative search (Olson 2009) for the pose of multiscan `query` in `field`'s frame, within
/// (±wxy, ±wxy, ±wth) of `guess`: a coarse pass over the whole window, then a fine one round
/// the best coarse pose. The covariance is that of the window's poses weighted by how well
/// each matches, so a corridor, which matches equally well all along, constrains only across.
Match correlativeMatch(const MatchField& field, const MultiscanPoints& query,
                       const dpmap::Pose2& guess, double wxy, double wth, double cell);

/// Every step of `path` moved with its keyframes: each step placed from the keyframes before
/// and after it by its increment from each in the old path, blended by its place between them.
std::vector<dpmap::Pose2> followKeyframes(const std::vector<dpmap::Pose2>& path,
                                          const std::vector<double>& arc,
                                          const std::vector<std::size_t>& kf,
                                          const std::vector<dpmap::Pose2>& moved);

}  // namespace dpslam::models
