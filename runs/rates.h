// Rates with binomial confidence intervals: what every table of Grasp /
// Reach / Success prints. Pure functions; no state, safe from any thread.
#pragma once

namespace wiser::runs {

// The two-sided 95% normal quantile used for every interval in the reports.
inline constexpr double kZ95 = 1.959963984540054;

struct Interval {
  double low = 0;
  double high = 0;
};

// Wilson score interval for k successes in n trials at normal quantile z:
//   centre = (k + z^2/2) / (n + z^2),
//   half   = z / (n + z^2) * sqrt(k (n - k) / n + z^2 / 4).
// Returns [0, 1] for n == 0 (nothing is known). Throws std::invalid_argument
// unless 0 <= k <= n.
Interval WilsonInterval(int k, int n, double z = kZ95);

// k of n with its point estimate and Wilson 95% interval. rate is 0 for n == 0.
struct Rate {
  int k = 0;
  int n = 0;
  double rate = 0;
  Interval wilson;
};
Rate MakeRate(int k, int n);

// Rounds to `decimals` places (half away from zero), so that canonical files
// print a fixed precision.
double RoundTo(double value, int decimals);

}  // namespace wiser::runs
