#pragma once
/// The DP-SLAM particle filter (thesis §4.3, §5.2; Eliazar & Parr 2003 §3): every particle is a
/// pose and a leaf of the ancestry tree, whose chain of ancestors is the particle's map.

#include "dpmap/DPMap.h"
#include "dpmap/Models.h"
#include "dpmap/PoseOrder.h"
#include "dpmap/Resampling.h"
#include "dpmap/ThreadPool.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

namespace dpmap {

struct FilterOptions {
  std::size_t particles = 100;             ///< P, the number of particles (maps) kept
  std::size_t proposals_per_particle = 1;  ///< K samples drawn from each particle per step
  double resample_ess_fraction = 0.5;      ///< resample when ESS < fraction * P (1 = always)
  ResamplingScheme resampling = ResamplingScheme::kSystematic;
  std::size_t threads = 0;  ///< the filter's threads (0 = one per core); the result is the same
  /// With K > 1: only the best prescore_keep * P of the P * K proposals, ranked by their
  /// particle's weight times the sensor's quick score, get the full score; the others weigh
  /// zero (DP-SLAM 0.1.1's pre-scoring; 0 = every proposal gets the full score).
  std::size_t prescore_keep = 0;
  /// With prescore_keep: rank each particle's K proposals on their own (the best
  /// prescore_keep of each) instead of all P * K together.
  bool prescore_per_particle = false;
  /// With K > 1, how the P survivors are drawn from the P * K proposals:
  ///  - kPool: P of all P * K by weight, at every step (DP-SLAM 0.1.1);
  ///  - kPerParticle: each particle keeps one of its own K, drawn by likelihood, and its weight
  ///    is multiplied by their mean likelihood (a sampled approximation of the optimal
  ///    proposal); particles are then resampled only when the ESS says so, as with K = 1.
  enum class Selection { kPool, kPerParticle } selection = Selection::kPool;
  /// Every log-likelihood (full and quick scores) is multiplied by this before it enters the
  /// weights (MRPT's powFactor): p(z | x, m)^power. The readings of one step (16 sonar cones,
  /// a segment's 40 scans) are not independent; summed as if they were, they make the weights
  /// so peaked that resampling keeps too few hypotheses. 1 = the plain product.
  double likelihood_power = 1;
  /// > 0: the power is chosen at every step from the data instead (adaptive tempering, as in
  /// sequential Monte Carlo samplers: Jasra et al. 2011, Zhou, Johansen & Aston 2016): the
  /// largest power in [min_likelihood_power, likelihood_power] for which the conditional ESS of
  /// the step's likelihoods, P (sum w_i l_i)^2 / sum w_i l_i^2 with w the weights before the
  /// step and l_i = p(z | x_i, m_i)^power, is at least this fraction of P. A step that would
  /// leave fewer hypotheses is tempered, a step that cannot tell them apart is not. 0 = off.
  double adaptive_power_ess_fraction = 0;
  /// The fraction `likelihood_power = auto` stands for, unless the config gives one.
  static constexpr double kAutoPowerEssFraction = 0.5;
  double min_likelihood_power = 0.001;  ///< the adaptive power's lower bound
  /// Sensor models that insert deltas (SensorModel::insertsDeltas) have each step's deltas
  /// recorded and applied in batches of particles holding about this many deltas (0 = all
  /// particles in one batch). Recorded deltas take 20-odd bytes each until applied, so the batch
  /// bounds the memory they need at any particle count; the map is the same for any size.
  std::size_t write_batch_deltas = std::size_t{1} << 18;

  void validate() const {
    if (particles == 0) throw InvalidArgument("filter: the number of particles must be >= 1");
    if (proposals_per_particle == 0)
      throw InvalidArgument("filter: proposals per particle must be >= 1");
    if (!(resample_ess_fraction >= 0 && resample_ess_fraction <= 1))
      throw InvalidArgument("filter: resample_ess_fraction must be in [0, 1]");
    if (prescore_keep > proposals_per_particle)
      throw InvalidArgument("filter: prescore_keep must be at most proposals_per_particle");
    if (!(likelihood_power > 0 && likelihood_power <= 1))
      throw InvalidArgument("filter: likelihood_power must be in (0, 1]");
    if (!(min_likelihood_power > 0 && likelihood_power >= min_likelihood_power))
      throw InvalidArgument("filter: likelihood_power must be at least min_likelihood_power");
    if (!(adaptive_power_ess_fraction >= 0 && adaptive_power_ess_fraction < 1))
      throw InvalidArgument("filter: adaptive_power_ess_fraction must be in [0, 1)");
    if (!(min_likelihood_power > 0 && min_likelihood_power <= likelihood_power))
      throw InvalidArgument("filter: min_likelihood_power must be in (0, likelihood_power]");
  }
};

struct Particle {
  Pose2 pose;             ///< world frame
  double log_weight = 0;  ///< normalised: log of the particle's probability
  NodeId node = kNoNode;  ///< its leaf in the ancestry tree
};

/// What one step did and how long each phase took (seconds).
struct StepStats {
  double predict_s = 0, weight_s = 0, resample_s = 0, write_s = 0, prune_s = 0;
  double ess = 0;  ///< effective sample size of the proposals' weights, before resampling
  double likelihood_power = 1;  ///< the power the step's likelihoods were raised to
  bool resampled = false;
  double best_log_likelihood = 0;
  std::size_t tree_nodes = 0;
  std::size_t map_entries = 0;
  std::size_t write_batches = 0;  ///< batches the recorded deltas were applied in (0: none)
  /// Generations since the particles' most recent common ancestor (the minimal tree's root):
  /// how far back the filter still holds alternative histories, so the longest stretch over
  /// which selection can still choose between them (a loop longer than that is closed, if at
  /// all, by the one history left).
  uint64_t common_ancestor_age = 0;
};

template <class Cell>
class ParticleFilter {
 public:
  /// All particles start at `initial_pose` (world frame) with an empty map.
  ParticleFilter(const FilterOptions& options, const Pose2& initial_pose)
      : opt_(options), pool_(options.threads), power_(options.likelihood_power) {
    opt_.validate();
    requireFinite(initial_pose, "ParticleFilter");
    map_.setThreadPool(&pool_);
    const NodeId root = map_.tree().addRoot(initial_pose);
    particles_.resize(opt_.particles);
    std::vector<NodeId> leaves(opt_.particles);
    const double uniform = -std::log(static_cast<double>(opt_.particles));
    for (std::size_t i = 0; i < opt_.particles; ++i)
      leaves[i] = map_.tree().addChild(root, initial_pose, uniform, 0);
    map_.prune({root}, leaves);
    for (std::size_t i = 0; i < opt_.particles; ++i)
      particles_[i] = {initial_pose, uniform, leaves[i]};
  }
  ParticleFilter(const ParticleFilter&) = delete;
  ParticleFilter& operator=(const ParticleFilter&) = delete;

  /// One generation of DP-SLAM. `odometry` is the odometry increment of the step in the robot
  /// frame; the observation is bound to `sensor`. `rng` advances by a fixed amount per step, and
  /// every particle draws from its own stream forked from it, so the result does not depend on
  /// the number of threads. If the motion model throws (a caller refusing a proposal), the
  /// filter is left as it was before the step: only `rng` has advanced.
  StepStats processStep(const Pose2& odometry, const MotionModel& motion,
                        const SensorModel<Cell>& sensor, Rng& rng) {
    requireFinite(odometry, "ParticleFilter::processStep (odometry)");
    return generation(
        [&](const Pose2& from, Rng& r, uint64_t&) { return motion.sample(from, odometry, r); },
        [&](const Pose2&, const Pose2& pose, uint64_t, const MapView<Cell>& map) {
          return sensor.logLikelihood(pose, map);
        },
        [&](const Pose2&, const Pose2& pose, uint64_t, MapUpdate<Cell>& update) {
          sensor.insert(pose, update);
        },
        sensor.insertsDeltas(), rng,
        [&](const Pose2&, const Pose2& pose, uint64_t, const MapView<Cell>& map) {
          return sensor.quickLogLikelihood(pose, map);
        });
  }

  /// Writes an observation into the map every particle shares, before the first generation:
  /// insert(update) writes through `update` into the common ancestor of all particles.
  /// Hierarchical SLAM seeds each segment's fresh map with the previous segment's last scans
  /// this way (DP-SLAM 0.1.1), so that the segment's first steps have a map to localise in.
  template <class Insert>
  void insertShared(Insert&& insert) {
    if (generation_ != 0)
      throw InvalidArgument("ParticleFilter::insertShared: only before the first generation");
    // After the constructor's prune every particle is a child of the root (or, with one
    // particle, the root's survivor itself).
    const NodeId shared = particles_.size() == 1 ? particles_[0].node : map_.tree().root();
    NodeMapUpdate<Cell> update(map_, shared);
    insert(static_cast<MapUpdate<Cell>&>(update));
  }

  /// For generation() callers without a cheaper score: pre-scoring then ranks by the full one.
  struct NoPrescore {};

  /// The generation itself, for any proposal and observation (hierarchical SLAM's high level
  /// proposes whole segment paths):
  ///   sample(from, rng, tag) -> new pose, may set `tag` (kept in the node's PathPoint);
  ///   score(from, pose, tag, map) -> log-likelihood (called in parallel: thread-safe);
  ///   insert(from, pose, tag, update) writes the observation into the new node's map;
  /// `from` is the pose of the particle the proposal was drawn from. With `insert_deltas`,
  /// insert is called in parallel with update = a DeltaRecorder (SensorModel::insertsDeltas).
  /// Nothing but scratch buffers changes until every proposal is drawn: if sample throws, the
  /// filter is as it was (only `rng` has advanced).
  template <class Sample, class Score, class Insert, class Prescore = NoPrescore>
  StepStats generation(Sample&& sample, Score&& score, Insert&& insert, bool insert_deltas,
                       Rng& rng, Prescore&& prescore = {}) {
    StepStats st;
    rng();  // new per-particle streams for this generation
    const auto t0 = Clock::now();
    // 1. Predict: x_t ~ p(x_t | x_{t-1}, u_t), K samples per particle.
    predict(sample, rng);
    ++generation_;  // every proposal drawn: from here on the step changes the filter
    const auto t1 = Clock::now();
    // 2. Weigh against each particle's own map: w_t ∝ w_{t-1} p(z_t | x_t, m_{t-1})^power.
    weigh(score, prescore, st);
    const auto t2 = Clock::now();
    // 3-4. Normalise; draw the ancestors (resample when the effective sample size is low).
    drawAncestors(rng, st);
    const auto t3 = Clock::now();
    // 5. Branch: a node for each new particle under its ancestor's; the tree kept minimal.
    branch(st.resampled);
    const auto t4 = Clock::now();
    // 6. Write z_t into each new node's map.
    write(insert, insert_deltas, st);
    particles_.swap(next_);
    st.predict_s = seconds(t0, t1);
    st.weight_s = seconds(t1, t2);
    st.resample_s = seconds(t2, t3);
    st.prune_s = seconds(t3, t4);
    st.write_s = seconds(t4, Clock::now());
    st.tree_nodes = map_.tree().size();
    st.map_entries = map_.entryCount();
    st.common_ancestor_age = generation_ - map_.tree().node(map_.tree().root()).generation;
    return st;
  }

  const std::vector<Particle>& particles() const { return particles_; }
  const DPMap<Cell>& map() const { return map_; }
  /// Index of the particle that descends from the highest-weighted proposal of the last step.
  std::size_t bestParticle() const { return best_; }
  uint64_t generationCount() const { return generation_; }
  /// A particle's whole trajectory through its ancestry, oldest first (DP-SLAM's smoothed path).
  std::vector<PathPoint> path(std::size_t particle) const {
    return map_.tree().pathOf(particles_.at(particle).node);
  }
  const FilterOptions& options() const { return opt_; }

 private:
  using Clock = std::chrono::steady_clock;
  static double seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  }

  /// Predict (thesis §4.3 step 1, eq. 12-14): proposals_[i K + k] is particle i's k-th draw
  /// from the motion model, each from its own stream of `rng`.
  template <class Sample>
  void predict(Sample& sample, const Rng& rng) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle, N = P * K;
    proposals_.resize(N);
    tags_.assign(N, 0);
    pool_.parallelFor(N, [&](std::size_t b, std::size_t e) {
      for (std::size_t j = b; j < e; ++j) {
        Rng r = rng.fork(j);
        proposals_[j] = sample(particles_[j / K].pose, r, tags_[j]);
        requireFinite(proposals_[j], "motion model");
      }
    });
  }

  /// Weigh against each particle's own map (thesis §4.3 step 2): w_t ∝ w_{t-1} p(z_t | x_t,
  /// m_{t-1})^power, the power fixed or chosen from the data (adaptivePower); thesis eq. 16-17 for
  /// the binary sonar model, DP-SLAM 2.0 eq. for penetration). Proposals are scored in the Z-order
  /// of the poses they were drawn from (PoseOrder): nearby particles read nearby cells, and the
  /// proposals of one particle, or of the copies of one particle, come one after the other (in
  /// index order) on the same map.
  template <class Score, class Prescore>
  void weigh(Score& score, Prescore& prescore, StepStats& st) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle, N = P * K;
    log_w_.resize(N);
    ll_.assign(N, 0.0);
    map_.prepareReads();
    from_.resize(P);
    for (std::size_t i = 0; i < P; ++i) from_[i] = particles_[i].pose;
    const std::vector<std::size_t>& by_pose = pose_order_.of(from_);
    order_.resize(N);
    for (std::size_t o = 0; o < P; ++o)
      for (std::size_t k = 0; k < K; ++k) order_[o * K + k] = by_pose[o] * K + k;
    const std::vector<std::size_t>& order = order_;
    read_keys_.resize(P);
    for (std::size_t i = 0; i < P; ++i) read_keys_[i] = map_.sharedReadKey(particles_[i].node);
    selectProposals(score, prescore, order);
    pool_.parallelFor(N, [&](std::size_t b, std::size_t e) {
      ReadMemo<Cell>& memo = threadMemo();
      memo.restart();
      for (std::size_t o = b; o < e; ++o) {
        const std::size_t j = order[o];
        const Particle& parent = particles_[j / K];
        if (!selected_[j]) continue;
        const double ll =
            score(parent.pose, proposals_[j], tags_[j], viewFor(order, o, b, e, memo));
        if (std::isnan(ll)) throw InvalidArgument("sensor model returned a NaN log-likelihood");
        ll_[j] = ll;
      }
    });
    power_ = opt_.adaptive_power_ess_fraction > 0 ? adaptivePower() : opt_.likelihood_power;
    st.likelihood_power = power_;
    for (std::size_t j = 0; j < N; ++j)
      log_w_[j] = selected_[j] ? particles_[j / K].log_weight + power_ * ll_[j]
                               : -std::numeric_limits<double>::infinity();
  }

  /// Normalise in log space, and draw the P ancestors: resample when the effective sample size
  /// is low (thesis §4.3 step 3), else each particle is its own.
  /// The candidates are the P * K proposals, or with per-particle selection one per
  /// particle (then the K proposals' mean likelihood is the particle's).
  void drawAncestors(Rng& rng, StepStats& st) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle;
    const bool per_particle = K > 1 && opt_.selection == FilterOptions::Selection::kPerParticle;
    if (per_particle) selectPerParticle(rng);
    const std::vector<double>& cand_log_w = per_particle ? cand_log_w_ : log_w_;
    normalizeLogWeights(cand_log_w, w_);
    st.ess = effectiveSampleSize(w_);
    st.best_log_likelihood = *std::max_element(cand_log_w.begin(), cand_log_w.end());
    st.resampled =
        (K > 1 && !per_particle) || st.ess < opt_.resample_ess_fraction * static_cast<double>(P);
    if (st.resampled) {
      picks_ = resample(opt_.resampling, w_, rng, P);  // P of the candidates
    } else {
      picks_.resize(P);
      for (std::size_t i = 0; i < P; ++i) picks_[i] = i;
    }
    ancestors_.resize(P);
    for (std::size_t i = 0; i < P; ++i)
      ancestors_[i] = per_particle ? candidates_[picks_[i]] : picks_[i];
  }

  /// Each new particle is a child of its ancestor's node. Particles drawn from the same
  /// proposal have the same map (their ancestor's map and z_t seen from the same pose):
  /// they share one node, which takes the write, with an empty leaf each under it
  /// (AncestryTree::addCopy). Keep the ancestry tree minimal (thesis §4.1, figure 19)
  /// before it writes: the ancestors nobody drew go first, with their entries, so the new
  /// ones can reuse the room; a node that is its ancestor's only child is merged with it
  /// and will write into the ancestor's entries in place.
  void branch(bool resampled) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle, N = P * K;
    old_leaves_.resize(P);
    for (std::size_t i = 0; i < P; ++i) old_leaves_[i] = particles_[i].node;
    next_.resize(P);
    leaves_.resize(P);
    group_of_.assign(N, kNoGroup);
    groups_.clear();
    for (std::size_t i = 0; i < P; ++i) {
      uint32_t& g = group_of_[ancestors_[i]];
      if (g == kNoGroup) {
        g = static_cast<uint32_t>(groups_.size());
        groups_.push_back({ancestors_[i], i, 0, kNoNode});
      }
      ++groups_[g].count;
    }
    best_ = 0;
    const double uniform = -std::log(static_cast<double>(P));
    for (std::size_t i = 0; i < P; ++i) {
      const std::size_t j = ancestors_[i];
      Group& g = groups_[group_of_[j]];
      const double lw = resampled ? uniform : std::log(w_[picks_[i]]);
      if (g.count == 1 || g.shared == kNoNode)
        g.shared =
            map_.tree().addChild(particles_[j / K].node, proposals_[j], lw, generation_, tags_[j]);
      // Copies only come from resampling, where every weight is `uniform`.
      leaves_[i] = g.count == 1 ? g.shared : map_.tree().addCopy(g.shared);
      next_[i] = {proposals_[j], lw, kNoNode};
      if (w_[picks_[i]] > w_[picks_[best_]]) best_ = i;  // the best surviving candidate
    }
    map_.prune(old_leaves_, leaves_);
    for (std::size_t i = 0; i < P; ++i) next_[i].node = leaves_[i];
    // A shared node may have been merged into its ancestor: its copies' parent is the survivor.
    writers_.resize(groups_.size());
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      const NodeId first = leaves_[groups_[g].first];
      writers_[g] = groups_[g].count == 1 ? first : map_.tree().node(first).parent;
    }
  }

  /// Update the map: each group's node takes z_t. Sensor models that insert deltas are
  /// recorded in parallel and applied tile by tile, in batches of groups.
  template <class Insert>
  void write(Insert& insert, bool insert_deltas, StepStats& st) {
    const std::size_t K = opt_.proposals_per_particle;
    const std::size_t G = groups_.size();
    if (insert_deltas) {
      // Batches of about write_batch_deltas deltas, sized from the deltas per group seen so far
      // (this step's, else the last step's; one group to start with, and all the rest once
      // groups were seen that record none).
      const std::size_t budget = opt_.write_batch_deltas;
      std::size_t done = 0, deltas = 0, most = 0;
      while (done < G) {
        const std::size_t per = done ? (deltas + done - 1) / done : deltas_per_group_;
        const std::size_t n =
            budget == 0 ? G - done
                        : std::clamp<std::size_t>(per ? budget / per : (done ? G : 1), 1, G - done);
        if (ops_.size() < n) ops_.resize(n);
        most = std::max(most, n);
        pool_.parallelFor(n, [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) {
            const std::size_t j = groups_[done + i].proposal;
            ops_[i].clear();
            // The writer's map before this step: new nodes' entries are in the cells' tails,
            // which reads take into account, so earlier batches' writes are no obstacle.
            const NodeMapView<Cell> before(map_, writers_[done + i]);
            DeltaRecorder<Cell> rec(ops_[i], static_cast<uint32_t>(i), &before);
            insert(particles_[j / K].pose, proposals_[j], tags_[j], rec);
          }
        });
        for (std::size_t i = 0; i < n; ++i) deltas += ops_[i].size();
        map_.applyDeltas(writers_.data() + done, ops_.data(), n, &pool_);
        done += n;
        ++st.write_batches;
      }
      // The buffers this step did not use are freed (their capacity is the memory to bound).
      ops_.resize(most);
      if (G > 0) deltas_per_group_ = std::max<std::size_t>(1, (deltas + G - 1) / G);
    } else {
      for (std::size_t g = 0; g < G; ++g) {
        const std::size_t j = groups_[g].proposal;
        NodeMapUpdate<Cell> update(map_, writers_[g]);
        insert(particles_[j / K].pose, proposals_[j], tags_[j], update);
      }
    }
    map_.indexWrites();
  }

  /// The map view for the proposal at scoring position o of the chunk [b, e): through the
  /// thread's memo when the proposal before or after it reads the same map (the copies of one
  /// node, the K proposals of one particle), directly otherwise (a memo nobody reuses only
  /// costs its stores).
  NodeMapView<Cell> viewFor(const std::vector<std::size_t>& order, std::size_t o, std::size_t b,
                            std::size_t e, ReadMemo<Cell>& memo) const {
    const std::size_t K = opt_.proposals_per_particle;
    const auto& key = read_keys_[order[o] / K];
    const auto same = [&](std::size_t q) { return read_keys_[order[q] / K].pre == key.pre; };
    const bool shared = key.epoch != 0 && ((o > b && same(o - 1)) || (o + 1 < e && same(o + 1)));
    return NodeMapView<Cell>(map_, key, shared ? &memo : nullptr);
  }
  static ReadMemo<Cell>& threadMemo() {
    static thread_local ReadMemo<Cell> memo;
    return memo;
  }

  /// Marks in selected_ the proposals that get the full score: all of them, or with
  /// prescore_keep the best by the quick score (ties: the earlier one).
  template <class Score, class Prescore>
  void selectProposals(Score& score, Prescore& prescore, const std::vector<std::size_t>& order) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle, N = P * K;
    const std::size_t keep = opt_.prescore_keep;
    selected_.assign(N, 1);
    if (keep == 0 || keep >= K) return;
    quick_.resize(N);
    pool_.parallelFor(N, [&](std::size_t b, std::size_t e) {
      ReadMemo<Cell>& memo = threadMemo();
      memo.restart();
      for (std::size_t o = b; o < e; ++o) {
        const std::size_t j = order[o];
        const Particle& parent = particles_[j / K];
        const NodeMapView<Cell> view = viewFor(order, o, b, e, memo);
        double q;
        if constexpr (std::is_same_v<std::decay_t<Prescore>, NoPrescore>)
          q = score(parent.pose, proposals_[j], tags_[j], view);
        else
          q = prescore(parent.pose, proposals_[j], tags_[j], view);
        if (std::isnan(q)) throw InvalidArgument("sensor model returned a NaN quick score");
        quick_[j] = parent.log_weight + power_ * q;
      }
    });
    const auto better = [&](std::size_t a, std::size_t b) { return quick_[a] > quick_[b]; };
    if (opt_.prescore_per_particle) {
      rank_.resize(K);
      for (std::size_t i = 0; i < P; ++i) {
        for (std::size_t k = 0; k < K; ++k) rank_[k] = i * K + k;
        std::stable_sort(rank_.begin(), rank_.end(), better);
        for (std::size_t k = keep; k < K; ++k) selected_[rank_[k]] = 0;
      }
    } else {
      rank_.resize(N);
      for (std::size_t j = 0; j < N; ++j) rank_[j] = j;
      std::stable_sort(rank_.begin(), rank_.end(), better);
      for (std::size_t r = keep * P; r < N; ++r) selected_[rank_[r]] = 0;
    }
  }

  /// FilterOptions::adaptive_power_ess_fraction: the largest power in [min, max] whose
  /// conditional ESS over the fully scored proposals reaches the target, a fraction of the P
  /// particles that the step keeps (of P * K proposals, or of those pre-scoring kept, P
  /// survive: the target is that of a one-proposal filter, not a share of the candidates).
  /// Bisection on the power; the conditional ESS falls as the power grows.
  double adaptivePower() const {
    const std::size_t K = opt_.proposals_per_particle, N = ll_.size();
    double top = -std::numeric_limits<double>::infinity(), w_top = top;
    std::size_t scored = 0;
    for (std::size_t j = 0; j < N; ++j)
      if (selected_[j]) {
        ++scored;
        top = std::max(top, ll_[j]);
        w_top = std::max(w_top, particles_[j / K].log_weight);
      }
    if (!std::isfinite(top)) return opt_.likelihood_power;
    const auto cess_fraction = [&](double power) {
      double s1 = 0, s2 = 0, sw = 0;
      for (std::size_t j = 0; j < N; ++j) {
        if (!selected_[j]) continue;
        const double w = std::exp(particles_[j / K].log_weight - w_top);
        const double l = std::exp(power * (ll_[j] - top));
        sw += w;
        s1 += w * l;
        s2 += w * l * l;
      }
      return s2 > 0 ? s1 * s1 / (s2 * sw) : 0.0;
    };
    // cess_fraction is the conditional ESS as a share of the scored proposals.
    const double target =
        opt_.adaptive_power_ess_fraction *
        std::min(1.0, static_cast<double>(particles_.size()) / static_cast<double>(scored));
    double lo = opt_.min_likelihood_power, hi = opt_.likelihood_power;
    if (cess_fraction(hi) >= target) return hi;
    if (cess_fraction(lo) <= target) return lo;
    for (int it = 0; it < 40 && hi - lo > 1e-4 * lo; ++it) {
      const double mid = std::sqrt(lo * hi);  // powers span decades: bisect the logarithm
      (cess_fraction(mid) >= target ? lo : hi) = mid;
    }
    return lo;
  }

  /// Per-particle selection: particle i's candidate is one of its K proposals, drawn in
  /// proportion to their weights from stream N + i of this generation, and its log weight is
  /// the log of their mean over the fully scored ones (-inf when none is).
  void selectPerParticle(const Rng& rng) {
    const std::size_t P = particles_.size(), K = opt_.proposals_per_particle, N = P * K;
    candidates_.resize(P);
    cand_log_w_.resize(P);
    for (std::size_t i = 0; i < P; ++i) {
      const double* lw = &log_w_[i * K];
      const double top = *std::max_element(lw, lw + K);
      std::size_t scored = 0;
      for (std::size_t k = 0; k < K; ++k) scored += selected_[i * K + k];
      if (top == -std::numeric_limits<double>::infinity()) {
        candidates_[i] = i * K;
        cand_log_w_[i] = top;
        continue;
      }
      double sum = 0;
      for (std::size_t k = 0; k < K; ++k) sum += std::exp(lw[k] - top);
      Rng r = rng.fork(N + i);
      double u = r.uniform() * sum;
      std::size_t k = 0;
      for (; k + 1 < K; ++k) {
        u -= std::exp(lw[k] - top);
        if (u < 0) break;
      }
      while (lw[k] == -std::numeric_limits<double>::infinity()) --k;  // u rounded past the end
      candidates_[i] = i * K + k;
      cand_log_w_[i] = top + std::log(sum / static_cast<double>(scored));
    }
  }

  FilterOptions opt_;
  ThreadPool pool_;
  DPMap<Cell> map_;
  std::vector<Particle> particles_, next_;
  std::vector<Pose2> proposals_, from_;
  PoseOrder pose_order_;
  std::vector<std::size_t> order_;                        // the proposals in scoring order
  std::vector<typename DPMap<Cell>::ReadKey> read_keys_;  // by particle: sharedReadKey
  std::vector<uint64_t> tags_;
  std::vector<double> log_w_, cand_log_w_, w_, quick_, ll_;
  double power_ = 1;  // the last step's likelihood power (pre-scoring ranks with it)
  std::vector<uint8_t> selected_;
  std::vector<std::size_t> rank_;
  std::vector<std::size_t> candidates_, picks_, ancestors_;
  std::vector<NodeId> old_leaves_, leaves_, writers_;
  /// The particles drawn from one proposal (step 5): they share the node `shared`.
  struct Group {
    std::size_t proposal, first, count;  // first: the lowest index of its particles
    NodeId shared;
  };
  static constexpr uint32_t kNoGroup = UINT32_MAX;
  std::vector<uint32_t> group_of_;  // by proposal
  std::vector<Group> groups_;
  std::vector<std::vector<DeltaOp<Cell>>> ops_;  // one batch's recorded deltas, by its groups
  std::size_t deltas_per_group_ = 0;             // the last step's, rounded up (0: none yet)
  std::size_t best_ = 0;
  uint64_t generation_ = 0;
};

}  // namespace dpmap
