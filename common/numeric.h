// Order statistics the benches and reports print. Pure functions; safe from
// any thread.
#pragma once

#include <vector>

namespace wiser::common {

// The median (mean of the two middle values for an even count); 0 for an
// empty input.
double Median(std::vector<double> values);

// The value at fraction `p` in [0, 1] of the sorted values (nearest rank,
// rounding half up): Percentile(v, 0.5) is the upper median of an even count,
// Percentile(v, 0.99) the 99th percentile. 0 for an empty input.
double Percentile(std::vector<double> values, double p);

}  // namespace wiser::common
