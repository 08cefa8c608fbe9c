#include "reports/metric_text.h"

#include <cstdio>

namespace wiser::reports {

std::string Fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, RoundTo(value, decimals));
  return text;
}

Rate MetricRate(const Counts& c, int metric) {
  switch (metric) {
    case 0:
      return c.Grasp();
    case 1:
      return c.Reach();
    default:
      return c.Success();
  }
}

}  // namespace wiser::reports
