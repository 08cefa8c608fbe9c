#include "runs/rates.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace wiser::runs {

Interval WilsonInterval(int k, int n, double z) {
  if (n < 0 || k < 0 || k > n) {
    throw std::invalid_argument("WilsonInterval: need 0 <= k <= n, got k=" + std::to_string(k) +
                                " n=" + std::to_string(n));
  }
  if (n == 0) return {0.0, 1.0};
  const double nn = n;
  const double z2 = z * z;
  const double centre = (k + z2 / 2) / (nn + z2);
  const double half = z / (nn + z2) * std::sqrt(k * (nn - k) / nn + z2 / 4);
  // Clamp the rounding error at the ends (k == 0 gives low == 0 exactly in
  // exact arithmetic).
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

Rate MakeRate(int k, int n) {
  Rate r;
  r.k = k;
  r.n = n;
  r.rate = n > 0 ? static_cast<double>(k) / n : 0.0;
  r.wilson = WilsonInterval(k, n);
  return r;
}

double RoundTo(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(value * scale) / scale;
  return r == 0 ? 0.0 : r;  // no "-0"
}

}  // namespace wiser::runs
