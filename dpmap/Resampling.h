#pragma once
/// Weight normalisation in log space and the four classic resamplers.

#include "dpmap/Types.h"

#include <cstddef>
#include <string>
#include <vector>

namespace dpmap {

enum class ResamplingScheme { kMultinomial, kSystematic, kStratified, kResidual };

/// Parses "multinomial" | "systematic" | "stratified" | "residual"; throws InvalidArgument.
ResamplingScheme parseResamplingScheme(const std::string& name);
const char* toString(ResamplingScheme s);

/// Turns log weights into normalised linear weights (log-sum-exp, so thousands of particles
/// times 180-beam log-likelihoods of -1e5 do not underflow). Throws on NaN or if every weight
/// is -inf. Returns the log of the normaliser (the log marginal likelihood increment).
double normalizeLogWeights(const std::vector<double>& log_w, std::vector<double>& w);

/// Effective sample size 1 / sum(w_i^2) of normalised weights.
double effectiveSampleSize(const std::vector<double>& w);

/// Draws `count` ancestor indices (sorted ascending) from normalised weights `w`. For every
/// scheme the expected number of copies of particle i is count * w_i.
std::vector<std::size_t> resample(ResamplingScheme scheme, const std::vector<double>& w, Rng& rng,
                                  std::size_t count);
inline std::vector<std::size_t> resample(ResamplingScheme scheme, const std::vector<double>& w,
                                         Rng& rng) {
  return resample(scheme, w, rng, w.size());
}

}  // namespace dpmap
