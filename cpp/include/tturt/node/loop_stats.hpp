// Loop timing statistics: fixed-bin histograms, no allocation after construction, so
// recording is real-time safe; percentiles are read at the status rate.
#pragma once

#include <cstdint>
#include <vector>

namespace tturt::node {

/// Histogram of non-negative samples in bins of `resolution` up to `range`; larger
/// samples land in an overflow bin (their percentile reads as `range`). Max is exact.
class Histogram {
 public:
  Histogram(double resolution, double range);
  void Add(double value);
  /// The q-quantile (q in [0, 1]) as the upper edge of its bin; 0 with no samples.
  double Percentile(double q) const;
  double max() const { return max_; }
  std::int64_t count() const { return count_; }

 private:
  double resolution_;
  std::vector<std::int64_t> bins_;  // last one: overflow
  std::int64_t count_ = 0;
  double max_ = 0.0;
};

/// What the daemons' fixed-rate loop measures every tick.
struct LoopStats {
  Histogram period_error_us{1.0, 20000.0};  ///< |wake-up - deadline|, 1 us bins to 20 ms
  Histogram compute_us{0.05, 2000.0};       ///< controller compute, 50 ns bins to 2 ms
  std::int64_t deadline_misses = 0;
  bool missed_since_status = false;
};

}  // namespace tturt::node
