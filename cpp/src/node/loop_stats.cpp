#include "tturt/node/loop_stats.hpp"

#include <algorithm>
#include <cmath>

namespace tturt::node {

Histogram::Histogram(double resolution, double range)
    : resolution_(resolution), bins_(static_cast<std::size_t>(std::ceil(range / resolution)) + 1, 0) {}

void Histogram::Add(double value) {
  if (!(value >= 0.0)) value = 0.0;  // NaN or negative: a clock oddity, count as zero
  const double index = std::floor(value / resolution_);
  const std::size_t last = bins_.size() - 1;
  ++bins_[index >= static_cast<double>(last) ? last : static_cast<std::size_t>(index)];
  ++count_;
  max_ = std::max(max_, value);
}

double Histogram::Percentile(double q) const {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::int64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_)));
  std::int64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    // The bin's upper edge, but never above the exact maximum (which lies in or above it).
    if (seen >= std::max<std::int64_t>(rank, 1)) return std::min(static_cast<double>(i + 1) * resolution_, max_);
  }
  return max_;
}

}  // namespace tturt::node
