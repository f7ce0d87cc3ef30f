#pragma once
// From a throughput series to one number with its uncertainty: where the start-up transient
// ends (MSER-5 truncation), the steady mean with a 95 % confidence interval (batch means),
// whether the steady part drifts, and whether the interval is tight enough to stop.

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace designer::metrics {

struct SteadyEstimate {
  bool steady = false;    ///< a steady window was found and it does not drift
  std::string reason;     ///< why not, if not ("no steady state", "drift", "too short", "no flow")
  size_t start = 0;       ///< first sample of the steady window (after truncation)
  double mean = 0;        ///< mean over the window
  double half_width = 0;  ///< 95 % confidence half-width of the mean (batch means)
  int batches = 0;        ///< batches used for the interval
  double drift = 0;       ///< second-half mean minus first-half mean, in units of the half-width
  double trend_t = 0;     ///< slope of the batch means over its standard error (Student's t)

  [[nodiscard]] double relative_half_width() const { return mean != 0 ? half_width / std::abs(mean) : 0; }
};

/// MSER-5: the truncation point (in samples, a multiple of 5) that minimises the standard
/// error of the remaining mean, searched over the first half of the series; nullopt when the
/// minimum is at the end of the search (the series has not settled).
[[nodiscard]] std::optional<size_t> mser5_truncation(const std::vector<double>& x);

/// Student's t quantile t_{0.975, dof} (two-sided 95 %).
[[nodiscard]] double t975(int dof);

/// Student's t quantile t_{0.995, dof} (two-sided 99 %).
[[nodiscard]] double t995(int dof);

/// Batch means of x[start..]: up to `max_batches` batches of equal size, each at least
/// `min_batch_size` samples (the oldest remainder is left out), their mean and the 95 %
/// half-width of it (Student's t). Fewer than 2 batches fit: no means, no interval.
struct BatchMeans {
  std::vector<double> means;
  double mean = 0;
  double sd = 0;  ///< standard deviation of the batch means
  double half_width = 0;
};
[[nodiscard]] BatchMeans batch_means(const std::vector<double>& x, size_t start, int max_batches, int min_batch_size);

/// The steady-state estimate of a series of per-interval values (e.g. mass per revolution).
/// The start-up MSER-5 finds is cut off only when it differs from the rest beyond 2 standard
/// errors (on short series MSER-5 also cuts noise).
/// Up to `max_batches` batches of equal size form the interval (10 by default), each at
/// least `min_batch_size` samples long (2 by default; one screw revolution for sub-revolution
/// samples, so that the flight's pulsation averages out within a batch); a drift of more
/// than 3 half-widths between the window's halves is not steady, nor is a trend of the batch
/// means that is significant (99 %) and moves the mean across the window by more than the
/// interval.
[[nodiscard]] SteadyEstimate estimate_steady(const std::vector<double>& x, int max_batches = 10,
                                             int min_batch_size = 2);

/// Stop rule: steady and the relative half-width below `target` (e.g. 0.03).
[[nodiscard]] bool precise_enough(const SteadyEstimate& e, double target);

/// Per-interval increments of a cumulative series sampled at `times`, over intervals of
/// `period` (e.g. one screw revolution): the mass conveyed in each whole interval.
[[nodiscard]] std::vector<double> increments_per_period(const std::vector<double>& times,
                                                        const std::vector<double>& cumulative, double period);

}  // namespace designer::metrics
