#include "dpmap/Resampling.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dpmap {

ResamplingScheme parseResamplingScheme(const std::string& name) {
  if (name == "multinomial") return ResamplingScheme::kMultinomial;
  if (name == "systematic") return ResamplingScheme::kSystematic;
  if (name == "stratified") return ResamplingScheme::kStratified;
  if (name == "residual") return ResamplingScheme::kResidual;
  throw InvalidArgument("unknown resampling scheme '" + name +
                        "' (multinomial, systematic, stratified, residual)");
}

const char* toString(ResamplingScheme s) {
  switch (s) {
    case ResamplingScheme::kMultinomial:
      return "multinomial";
    case ResamplingScheme::kSystematic:
      return "systematic";
    case ResamplingScheme::kStratified:
      return "stratified";
    case ResamplingScheme::kResidual:
      return "residual";
  }
  return "?";
}

double normalizeLogWeights(const std::vector<double>& log_w, std::vector<double>& w) {
  if (log_w.empty()) throw InvalidArgument("normalizeLogWeights: no weights");
  double mx = -std::numeric_limits<double>::infinity();
  for (double l : log_w) {
    if (std::isnan(l)) throw InvalidArgument("normalizeLogWeights: NaN log weight");
    if (l == std::numeric_limits<double>::infinity())
      throw InvalidArgument("normalizeLogWeights: +inf log weight");
    mx = std::max(mx, l);
  }
  if (mx == -std::numeric_limits<double>::infinity())
    throw InvalidArgument("normalizeLogWeights: every weight is zero");
  w.resize(log_w.size());
  double sum = 0;
  for (std::size_t i = 0; i < log_w.size(); ++i) sum += (w[i] = std::exp(log_w[i] - mx));
  for (double& x : w) x /= sum;
  return mx + std::log(sum);
}

double effectiveSampleSize(const std::vector<double>& w) {
  double s = 0;
  for (double x : w) s += x * x;
  return s > 0 ? 1.0 / s : 0.0;
}

namespace {

// Inverse-CDF lookup of sorted points u_0 <= u_1 <= ... in [0, 1).
std::vector<std::size_t> fromSortedPoints(const std::vector<double>& w,
                                          const std::vector<double>& u) {
  std::vector<std::size_t> out;
  out.reserve(u.size());
  std::size_t i = 0;
  double cdf = w[0];
  for (double x : u) {
    while (x >= cdf && i + 1 < w.size()) cdf += w[++i];
    out.push_back(i);
  }
  return out;
}

std::vector<std::size_t> multinomial(const std::vector<double>& w, std::size_t n, Rng& rng) {
  // Sorted uniforms by normalised exponential spacings: O(n), no sort needed.
  std::vector<double> u(n);
  double acc = 0;
  for (std::size_t k = 0; k < n; ++k) u[k] = (acc += -std::log(1.0 - rng.uniform()));
  const double total = acc - std::log(1.0 - rng.uniform());
  for (double& x : u) x /= total;
  return fromSortedPoints(w, u);
}

}  // namespace

std::vector<std::size_t> resample(ResamplingScheme scheme, const std::vector<double>& w, Rng& rng,
                                  std::size_t n) {
  if (w.empty() || n == 0) throw InvalidArgument("resample: no particles");
  for (double x : w)
    if (!(x >= 0) || !std::isfinite(x)) throw InvalidArgument("resample: invalid weight");
  switch (scheme) {
    case ResamplingScheme::kMultinomial:
      return multinomial(w, n, rng);
    case ResamplingScheme::kSystematic: {
      std::vector<double> u(n);
      const double u0 = rng.uniform();
      for (std::size_t k = 0; k < n; ++k)
        u[k] = (static_cast<double>(k) + u0) / static_cast<double>(n);
      return fromSortedPoints(w, u);
    }
    case ResamplingScheme::kStratified: {
      std::vector<double> u(n);
      for (std::size_t k = 0; k < n; ++k)
        u[k] = (static_cast<double>(k) + rng.uniform()) / static_cast<double>(n);
      return fromSortedPoints(w, u);
    }
    case ResamplingScheme::kResidual: {
      // Deterministic floor(N w_i) copies, then the remainder multinomially on the residuals.
      std::vector<std::size_t> out;
      out.reserve(n);
      std::vector<double> residual(w.size());
      double rsum = 0;
      for (std::size_t i = 0; i < w.size(); ++i) {
        const double nw = static_cast<double>(n) * w[i];
        const auto copies = static_cast<std::size_t>(std::floor(nw));
        out.insert(out.end(), copies, i);
        rsum += (residual[i] = nw - static_cast<double>(copies));
      }
      if (out.size() < n) {
        if (rsum > 0)
          for (double& r : residual) r /= rsum;
        else
          residual = w;
        const auto rest = multinomial(residual, n - out.size(), rng);
        out.insert(out.end(), rest.begin(), rest.end());
      }
      out.resize(n);  // rounding can never add more, but guard anyway
      std::sort(out.begin(), out.end());
      return out;
    }
  }
  return {};
}

}  // namespace dpmap
