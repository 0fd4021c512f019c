// Resamplers: the expected number of copies of each particle is count * w_i.

#include "dpmap/Resampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace dpmap {
namespace {

class ResamplerTest : public ::testing::TestWithParam<ResamplingScheme> {};

TEST_P(ResamplerTest, ExpectedCopiesMatchWeights) {
  const std::vector<double> w = {0.30, 0.02, 0.15, 0.0, 0.08, 0.25, 0.01, 0.19};
  const std::size_t N = w.size();
  const int R = 40000;
  Rng rng(12345);
  std::vector<double> copies(N, 0);
  for (int r = 0; r < R; ++r) {
    const auto idx = resample(GetParam(), w, rng);
    ASSERT_EQ(idx.size(), N);
    ASSERT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    for (auto i : idx) copies[i] += 1;
  }
  for (std::size_t i = 0; i < N; ++i) {
    const double mean = copies[i] / R;
    // Tolerance: the copy count of particle i in one draw has variance at most
    // N w (1 - w) (multinomial; the other schemes have less), so the mean over R draws has
    // standard error sqrt(N w (1 - w) / R) (<= 0.0072 here). Five standard errors (plus a tiny
    // floor) make a false failure a ~1e-6 event; a scheme with a bias of 0.05 copies or more
    // on any particle fails.
    const double se = std::sqrt(N * w[i] * (1 - w[i]) / R);
    EXPECT_NEAR(mean, N * w[i], 5 * se + 1e-9) << toString(GetParam()) << " particle " << i;
  }
  EXPECT_EQ(copies[3], 0) << "a zero-weight particle was copied";
}

TEST_P(ResamplerTest, DrawsFewerThanTheParticleCount) {
  std::vector<double> w(40, 1.0 / 40);
  Rng rng(3);
  const auto idx = resample(GetParam(), w, rng, 10);
  EXPECT_EQ(idx.size(), 10u);
  for (auto i : idx) EXPECT_LT(i, 40u);
}

TEST_P(ResamplerTest, SameSeedSameDraws) {
  const std::vector<double> w = {0.1, 0.2, 0.3, 0.4};
  Rng a(99), b(99);
  EXPECT_EQ(resample(GetParam(), w, a), resample(GetParam(), w, b));
}

INSTANTIATE_TEST_SUITE_P(AllSchemes, ResamplerTest,
                         ::testing::Values(ResamplingScheme::kMultinomial,
                                           ResamplingScheme::kSystematic,
                                           ResamplingScheme::kStratified,
                                           ResamplingScheme::kResidual));

TEST(Resampling, LowVarianceSchemesAreExactForUniformWeights) {
  std::vector<double> w(10, 0.1);
  Rng rng(1);
  for (auto s : {ResamplingScheme::kSystematic, ResamplingScheme::kResidual}) {
    const auto idx = resample(s, w, rng);
    for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(idx[i], i) << toString(s);
  }
}

TEST(Resampling, NormalisesHugeNegativeLogWeightsWithoutUnderflow) {
  // 180 beams x thousands of particles give log-likelihoods far below log(DBL_MIN) = -708.
  std::vector<double> lw = {-1e5, -1e5 - std::log(3.0), -2e5,
                            -std::numeric_limits<double>::infinity()};
  std::vector<double> w;
  const double lz = normalizeLogWeights(lw, w);
  EXPECT_NEAR(w[0], 0.75, 1e-12);
  EXPECT_NEAR(w[1], 0.25, 1e-12);
  EXPECT_EQ(w[2], 0.0);
  EXPECT_EQ(w[3], 0.0);
  EXPECT_NEAR(lz, -1e5 + std::log(4.0 / 3.0), 1e-6);
  EXPECT_NEAR(effectiveSampleSize(w), 1.0 / (0.75 * 0.75 + 0.25 * 0.25), 1e-9);
}

TEST(Resampling, RejectsBadInput) {
  std::vector<double> w;
  EXPECT_THROW(normalizeLogWeights({}, w), InvalidArgument);
  EXPECT_THROW(normalizeLogWeights({0.0, std::nan("")}, w), InvalidArgument);
  EXPECT_THROW(normalizeLogWeights({-std::numeric_limits<double>::infinity()}, w), InvalidArgument);
  Rng rng(1);
  EXPECT_THROW(resample(ResamplingScheme::kSystematic, {0.5, std::nan("")}, rng), InvalidArgument);
  EXPECT_THROW(resample(ResamplingScheme::kSystematic, {}, rng), InvalidArgument);
  EXPECT_THROW(parseResamplingScheme("bogus"), InvalidArgument);
  EXPECT_EQ(parseResamplingScheme("residual"), ResamplingScheme::kResidual);
}

}  // namespace
}  // namespace dpmap
