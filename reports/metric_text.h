// What every report format and the static site share: the three metrics by
// number (0 Grasp, 1 Reach, 2 Success), their names and titles, and numbers
// at a fixed precision. Pure functions; thread-safe.
#pragma once

#include <string>

#include "reports/run_data.h"

namespace wiser::reports {

inline constexpr const char* kMetricNames[] = {"grasp", "reach", "success"};
inline constexpr const char* kMetricTitles[] = {"Grasp", "Reach", "Success"};

// `value` rounded half away from zero to `decimals` places (RoundTo) and
// printed with exactly that many: Fixed(0.125, 2) == "0.13".
std::string Fixed(double value, int decimals);

// The rate of metric `metric` (0 grasp, 1 reach, anything else success).
Rate MetricRate(const Counts& counts, int metric);

}  // namespace wiser::reports
