#include "runs/rates.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace wiser::runs {
namespace {

// Reference values from an independent evaluation (Python, double precision)
// of (k + z^2/2 +- z sqrt(k(n-k)/n + z^2/4)) / (n + z^2), z = 1.959963984540054;
// 47/100 agrees with statsmodels' proportion_confint(method="wilson") to 4
// decimals (0.3751, 0.5671).
TEST(WilsonIntervalTest, MatchesKnownValues) {
  struct Case {
    int k, n;
    double low, high;
  };
  const Case cases[] = {
      {0, 10, 0.0, 0.277533},   // upper = z^2 / (n + z^2)
      {10, 10, 0.722467, 1.0},  // mirror of the above
      {5, 10, 0.236593, 0.763407},   {1, 12, 0.014865, 0.353880},
      {47, 100, 0.375108, 0.567111}, {250, 288, 0.824082, 0.902340},
  };
  for (const Case& c : cases) {
    const Interval w = WilsonInterval(c.k, c.n);
    EXPECT_NEAR(w.low, c.low, 1e-6) << c.k << "/" << c.n;
    EXPECT_NEAR(w.high, c.high, 1e-6) << c.k << "/" << c.n;
  }
}

TEST(WilsonIntervalTest, EmptyIsTheWholeRangeAndBadCountsThrow) {
  const Interval w = WilsonInterval(0, 0);
  EXPECT_EQ(w.low, 0.0);
  EXPECT_EQ(w.high, 1.0);
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(-1, 2), std::invalid_argument);
  try {
    WilsonInterval(3, 2);
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "WilsonInterval: need 0 <= k <= n, got k=3 n=2");
  }
}

TEST(RateTest, PointEstimateAndInterval) {
  const Rate r = MakeRate(3, 4);
  EXPECT_EQ(r.k, 3);
  EXPECT_EQ(r.n, 4);
  EXPECT_EQ(r.rate, 0.75);
  EXPECT_LT(r.wilson.low, 0.75);
  EXPECT_GT(r.wilson.high, 0.75);
  EXPECT_EQ(MakeRate(0, 0).rate, 0.0);
}

TEST(RoundToTest, FixedPrecisionWithoutNegativeZero) {
  EXPECT_EQ(RoundTo(0.123456, 4), 0.1235);
  EXPECT_EQ(RoundTo(2.5, 0), 3.0);
  EXPECT_FALSE(std::signbit(RoundTo(-0.00001, 2)));
}

}  // namespace
}  // namespace wiser::runs
