#pragma once
/// A sonar model for a wide beam (a cone of about 25°), on DP-SLAM 2.0's penetration cells.
///
/// What a sonar reports is the range of the nearest surface inside its cone that sends an echo
/// back, not the range along one ray (Moravec & Elfes 1985; Leonard & Durrant-Whyte 1992). The
/// model follows that in both directions:
///  - Likelihood: the cone is traced as `cone_rays` rays. Along each ray the particle's map
///    gives the distribution of the first stop (DP-SLAM 2.0: a cell crossed over length x stops
///    the ray with probability 1 - exp(-x h / d)); the cone's first echo is the nearest of its
///    rays' stops, P(no echo before t) = prod_k P(ray k passes t), and the reading is that
///    distance plus N(0, sigma^2), mixed with a uniform outlier density.
///  - A reading without an echo is no evidence: a smooth wall at a grazing angle reflects the
///    sound away and stays silent (Konolige 1997, MURIEL), so it neither weighs the particle nor
///    writes free space beyond `no_return_free_m` (default nothing).
///  - Insertion (the forward model turned into counts, Thrun 2003): every ray across the cone
///    is free up to the range minus `free_margin_sigmas` sigma (nothing in the cone was nearer),
///    and the rays' ends on the arc at the range share what the reading says of them: one ray
///    answered first and stopped for sure (which one, in proportion to how likely the
///    particle's map makes its end cell to be a surface; Konolige 1997), and each other ray
///    stopped with that likelihood. A wall seen square-on soon stops every ray of the arc;
///    stops put on arc cells that are not on a surface are cleared by other readings that
///    cross them. Rays are spaced at most one cell apart at the range.
///  - A reading that the particle's map explains as an outlier is not written into that map:
///    crosstalk, multipath and the far echo heard past a smooth wall the cone met at a grazing
///    angle would otherwise free a whole cone through walls the map already holds. The
///    posterior of the likelihood's outlier component, given the map the reading was weighed
///    against, decides (Thrun, Burgard & Fox 2005 §6.3 use the same responsibilities to learn
///    a beam model's mixture); weighing remembers it per pose, so the insert reads no map.

#include "models/SensorModels.h"

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace dpslam::models {

struct SonarConeOptions {
  double resolution_m = 0.05;         ///< map cell size
  double sigma_m = 0.053;             ///< range noise (thesis §3.5)
  int cone_rays = 7;                  ///< rays across the cone for the likelihood (edges included)
  int max_insert_rays = 48;           ///< most rays across the cone for an insertion
  double outlier_probability = 0.05;  ///< weight of a uniform "random reading" (crosstalk)
  double unknown_stop_per_m = 0.5;    ///< opacity h/d assumed for cells never observed
  double free_margin_sigmas = 2.0;    ///< free space ends this many sigmas before the range
  double no_return_free_m = 0.0;      ///< free space written for a reading without echo
  /// A reading more likely than this to be an outlier, given the particle's map, is not
  /// written into it (1: every reading is).
  double insert_max_outlier_posterior = 0.2;
  /// How the arc's cells share a reading's stop. The filter: the ray that answered first,
  /// drawn in proportion to each cell's prior, stopped for sure and every other ray with its
  /// prior. A map written along a fixed path (a single exact particle after the loop
  /// closure): each cell its posterior of being a surface given that one of the arc's cells
  /// is, w_i / (1 - prod_j (1 - w_j)), with cells the map does not know at a prior of 0.1.
  bool arc_posterior = false;
  void validate() const;
};

class SonarConeModel final : public dpmap::SensorModel<dpmap::PenetrationCell> {
 public:
  SonarConeModel(const SonarConeOptions& o, const RangeScanData& scan);
  double logLikelihood(const dpmap::Pose2& pose,
                       const dpmap::MapView<dpmap::PenetrationCell>& map) const override;
  void insert(const dpmap::Pose2& pose,
              dpmap::MapUpdate<dpmap::PenetrationCell>& map) const override;
  /// Adds to d and h only; the arc's share of the stop is read from MapUpdate::before.
  bool insertsDeltas() const override { return true; }

  /// Which of the scan's readings insert() writes at `pose` (1) and which it leaves out as
  /// outliers (0), given the map the pose is weighed against; remembered from logLikelihood.
  std::vector<uint8_t> writtenReadings(const dpmap::Pose2& pose,
                                       const dpmap::MapView<dpmap::PenetrationCell>& map) const;

  /// p(r | cone at sensor pose (wx, wy) heading (wc, ws), map), outliers included.
  double readingLikelihood(double wx, double wy, double wc, double ws, double range,
                           const dpmap::MapView<dpmap::PenetrationCell>& map) const;

 private:
  /// Multiplies cone_survival[b] by the probability that the ray passes the end of bin b.
  void rayPassProbabilities(double wx, double wy, double wc, double ws, double length,
                            const dpmap::MapView<dpmap::PenetrationCell>& map,
                            double* cone_survival, std::size_t bins) const;

  struct PoseKey {
    double x, y, theta;
    bool operator==(const PoseKey& o) const { return x == o.x && y == o.y && theta == o.theta; }
  };
  struct PoseKeyHash {
    std::size_t operator()(const PoseKey& k) const;
  };
  /// The per-reading likelihoods at one pose: log p(z | pose, map), and which readings to write.
  double weigh(const dpmap::Pose2& pose, const dpmap::MapView<dpmap::PenetrationCell>& map,
               std::vector<uint8_t>* written) const;

  SonarConeOptions o_;
  dpmap::GridGeometry grid_;
  const RangeScanData& scan_;
  std::vector<RobotRay> sensors_;  // one per beam: the sensor and its axis
  std::vector<double> offsets_c_;  // cos and sin of the likelihood rays' offsets from the axis
  std::vector<double> offsets_s_;
  // The readings to write at each pose weighed this step (the model lives for one step).
  mutable std::mutex written_mutex_;
  mutable std::unordered_map<PoseKey, std::vector<uint8_t>, PoseKeyHash> written_;
};

}  // namespace dpslam::models
