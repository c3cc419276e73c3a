#include "slgp/engine/rng.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace slgp {
namespace {

TEST(Rng, SameSeedSameSequence) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    differs = differs || x != c.next_u64();
  }
  EXPECT_TRUE(differs);
}

TEST(Rng, StreamsAreIndependentOfOrder) {
  Rng s3 = Rng::stream(7, 3);
  Rng s4 = Rng::stream(7, 4);
  const uint64_t first3 = s3.next_u64();
  EXPECT_NE(first3, s4.next_u64());
  EXPECT_EQ(first3, Rng::stream(7, 3).next_u64());
  EXPECT_NE(first3, Rng::stream(8, 3).next_u64());
}

TEST(Rng, UniformMomentsAndRange) {
  Rng rng(1);
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < kN; ++i) {
    const float u = rng.uniform_float();
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    sum += u;
    sum2 += u * u;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.005);
  EXPECT_NEAR(sum2 / kN - 0.25, 1.0 / 12.0, 0.003);
}

TEST(Rng, NormalMoments) {
  Rng rng(2);
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = rng.normal();
    sum += z;
    sum2 += z * z;
    sum4 += z * z * z * z;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.01);
  EXPECT_NEAR(sum2 / kN, 1.0, 0.02);
  EXPECT_NEAR(sum4 / kN, 3.0, 0.1);
}

// The bulk draws: moments, the share within 1σ and 2σ, the bound |z| < 5.9,
// lengths that are not a whole number of chunks, and the seed alone deciding
// the numbers.
TEST(Rng, FillNormalMomentsTailsAndLengths) {
  Rng rng(3);
  std::vector<float> z(200001);  // odd: the last pair gives one value
  rng.fill_normal(z);
  double sum = 0, sum2 = 0, sum4 = 0;
  int within_1 = 0, within_2 = 0;
  for (const float v : z) {
    ASSERT_TRUE(std::isfinite(v));
    ASSERT_LT(std::abs(v), 5.9f);
    sum += v;
    sum2 += double{v} * v;
    sum4 += double{v} * v * v * v;
    within_1 += std::abs(v) < 1.0f;
    within_2 += std::abs(v) < 2.0f;
  }
  const double n = static_cast<double>(z.size());
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
  EXPECT_NEAR(sum4 / n, 3.0, 0.1);
  EXPECT_NEAR(within_1 / n, 0.6827, 0.005);
  EXPECT_NEAR(within_2 / n, 0.9545, 0.003);

  for (const size_t length : {size_t{0}, size_t{1}, size_t{3}, size_t{255}, size_t{256}, size_t{257}, size_t{1000}}) {
    std::vector<float> a(length, NAN), b(length, NAN);
    Rng first(9), second(9);
    first.fill_normal(a);
    second.fill_normal(b);
    EXPECT_EQ(a, b) << length;
    for (const float v : a) EXPECT_TRUE(std::isfinite(v)) << length;
  }
  std::vector<float> other(1000);
  Rng(10).fill_normal(other);
  std::vector<float> base(1000);
  Rng(9).fill_normal(base);
  EXPECT_NE(base, other);
}

TEST(Rng, UniformIntIsUnbiasedAndInRange) {
  Rng rng(3);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const uint64_t k = rng.uniform_int(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

}  // namespace
}  // namespace slgp
