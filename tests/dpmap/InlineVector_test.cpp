// InlineVector (a cell's entries): random sequences of the operations the map uses give what
// std::vector gives, inline or on the heap, and the storage moves between the two as sizes say.

#include "dpmap/InlineVector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

namespace dpmap {
namespace {

struct Item {
  uint32_t key = 7;  // a default that value-initialisation must give
  uint32_t up = 0;
  float value = 0;
  friend bool operator==(const Item& a, const Item& b) {
    return a.key == b.key && a.up == b.up && a.value == b.value;
  }
};

template <class V>
void expectSame(const V& got, const std::vector<Item>& want, int step) {
  ASSERT_EQ(got.size(), want.size()) << "step " << step;
  ASSERT_EQ(got.empty(), want.empty()) << "step " << step;
  ASSERT_GE(got.capacity(), got.size()) << "step " << step;
  for (std::size_t i = 0; i < want.size(); ++i) ASSERT_EQ(got[i], want[i]) << "step " << step;
  ASSERT_TRUE(std::equal(got.begin(), got.end(), want.begin(), want.end())) << "step " << step;
  ASSERT_TRUE(std::equal(got.rbegin(), got.rend(), want.rbegin(), want.rend())) << "step " << step;
  if (!want.empty()) {
    ASSERT_EQ(got.back(), want.back()) << "step " << step;
  }
}

template <uint32_t N>
void randomSequences(uint32_t seed) {
  std::mt19937 rng(seed);
  InlineVector<Item, N> v;
  std::vector<Item> oracle;
  for (int step = 0; step < 20000; ++step) {
    const int op = static_cast<int>(rng() % 100);
    if (op < 45) {
      const Item it{static_cast<uint32_t>(rng()), static_cast<uint32_t>(step), 0.5f * step};
      v.push_back(it);
      oracle.push_back(it);
    } else if (op < 50 && !oracle.empty()) {  // push_back of one of its own elements
      const std::size_t i = rng() % oracle.size();
      v.push_back(v[i]);
      oracle.push_back(oracle[i]);
    } else if (op < 70) {  // shrink or grow, as prune and the merge buffer do
      const std::size_t n = rng() % (oracle.size() + 4);
      v.resize(n);
      oracle.resize(n);
    } else if (op < 78) {
      v.shrink_to_fit();
      ASSERT_EQ(v.heapBytes(), v.size() <= N ? 0u : v.size() * sizeof(Item)) << "step " << step;
    } else if (op < 85 && !oracle.empty()) {  // in-place writes through data() and sort
      std::sort(v.begin(), v.end(), [](const Item& a, const Item& b) { return a.key < b.key; });
      std::sort(oracle.begin(), oracle.end(),
                [](const Item& a, const Item& b) { return a.key < b.key; });
      v.data()[0].value += 1;
      oracle[0].value += 1;
    } else if (op < 92) {  // copies, both ways
      const InlineVector<Item, N> copy(v);
      expectSame(copy, oracle, step);
      InlineVector<Item, N> other;
      other.push_back({1, 2, 3});
      other = v;
      expectSame(other, oracle, step);
    } else if (op < 94) {
      v.clear();
      oracle.clear();
    }
    expectSame(v, oracle, step);
    if (::testing::Test::HasFatalFailure()) return;
    if (v.size() <= N && v.capacity() == N) {
      ASSERT_EQ(v.heapBytes(), 0u);
    }
    if (oracle.size() > 60) {  // keep sizes around the inline capacity most of the time
      v.resize(rng() % 3);
      oracle.resize(v.size());
    }
  }
}

TEST(InlineVector, RandomSequencesMatchStdVector) {
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    randomSequences<1>(seed);
    randomSequences<2>(seed);
    randomSequences<5>(seed);
  }
}

TEST(InlineVector, ElementsStayInsideUntilTheyNoLongerFit) {
  InlineVector<Item, 1> v;
  EXPECT_EQ(v.capacity(), 1u);
  v.push_back({1, 0, 0});
  EXPECT_EQ(v.heapBytes(), 0u);
  EXPECT_EQ(static_cast<const void*>(v.data()), static_cast<const void*>(&v));
  v.push_back({2, 0, 0});
  EXPECT_GE(v.heapBytes(), 2 * sizeof(Item));
  v.resize(1);
  v.shrink_to_fit();  // back inside
  EXPECT_EQ(v.heapBytes(), 0u);
  EXPECT_EQ(v[0].key, 1u);
  v.resize(3);  // value-initialised
  EXPECT_EQ(v[2].key, 7u);
  // The slot of a cell stays as small as a std::vector's with its two counters.
  EXPECT_LE(sizeof(InlineVector<Item, 1>), 24u);
}

}  // namespace
}  // namespace dpmap
