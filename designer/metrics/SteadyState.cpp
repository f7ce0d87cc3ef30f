#include "designer/metrics/SteadyState.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace designer::metrics {
namespace {

double mean_of(const std::vector<double>& x, size_t from, size_t to) {
  return std::accumulate(x.begin() + static_cast<long>(from), x.begin() + static_cast<long>(to), 0.0) /
         static_cast<double>(to - from);
}

}  // namespace

std::optional<size_t> mser5_truncation(const std::vector<double>& x) {
  // Batch means of 5 smooth the series; MSER(d) = Σ_{j>=d} (b_j − b̄_d)² / (k − d)².
  const size_t k = x.size() / 5;
  if (k < 4) return std::nullopt;
  std::vector<double> b(k);
  for (size_t j = 0; j < k; ++j) b[j] = mean_of(x, 5 * j, 5 * j + 5);
  size_t best = 0;
  double best_value = INFINITY;
  const size_t last = k / 2;
  for (size_t d = 0; d <= last; ++d) {
    const double m = mean_of(b, d, k);
    double ss = 0;
    for (size_t j = d; j < k; ++j) ss += (b[j] - m) * (b[j] - m);
    const double n = static_cast<double>(k - d);
    const double value = ss / (n * n);
    if (value < best_value) best_value = value, best = d;
  }
  // A minimum at the edge of the search means the transient has not ended within half the
  // series: there is no steady window yet.
  if (best == last && k > 8) return std::nullopt;
  return 5 * best;
}

namespace {

// A two-sided Student t quantile: tabulated for 1..30 degrees of freedom, beyond that the
// normal quantile z plus its first correction c / dof.
struct TQuantile {
  std::array<double, 31> table;  // [0] unused
  double z, c;
  [[nodiscard]] double at(int dof) const {
    if (dof < 1) return INFINITY;
    if (dof <= 30) return table[static_cast<size_t>(dof)];
    return z + c / dof;
  }
};

}  // namespace

double t975(int dof) {
  static constexpr TQuantile q{
      {0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
       2.120, 2.110,  2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042},
      1.959964,
      2.37};  // within 0.1 % beyond 30
  return q.at(dof);
}

double t995(int dof) {
  static constexpr TQuantile q{
      {0,     63.657, 9.925, 5.841, 4.604, 4.032, 3.707, 3.499, 3.355, 3.250, 3.169, 3.106, 3.055, 3.012, 2.977, 2.947,
       2.921, 2.898,  2.878, 2.861, 2.845, 2.831, 2.819, 2.807, 2.797, 2.787, 2.779, 2.771, 2.763, 2.756, 2.750},
      2.575829,
      4.92};  // (z^3 + z) / 4: within 0.4 % beyond 30
  return q.at(dof);
}

BatchMeans batch_means(const std::vector<double>& x, size_t start, int max_batches, int min_batch_size) {
  BatchMeans b;
  const size_t n = start < x.size() ? x.size() - start : 0;
  // As many batches as possible up to max_batches, each min_batch_size long.
  const int batches = static_cast<int>(
      std::min<size_t>(static_cast<size_t>(max_batches), n / static_cast<size_t>(std::max(min_batch_size, 1))));
  if (batches < 2) return b;
  const size_t size = n / static_cast<size_t>(batches);
  const size_t first = x.size() - size * static_cast<size_t>(batches);  // drop the oldest remainder
  for (int j = 0; j < batches; ++j) b.means.push_back(mean_of(x, first + j * size, first + (j + 1) * size));
  b.mean = std::accumulate(b.means.begin(), b.means.end(), 0.0) / batches;
  double ss = 0;
  for (double v : b.means) ss += (v - b.mean) * (v - b.mean);
  b.sd = std::sqrt(ss / (batches - 1));
  b.half_width = t975(batches - 1) * b.sd / std::sqrt(static_cast<double>(batches));
  return b;
}

namespace {

// MSER-5 on a short series truncates on noise: with 4-6 batches of 5, leaving out a first
// batch a little off the rest lowers its criterion even when nothing settles there (the
// section flux of the main job's 10 deg virgin run: a head 0.1 g/rev, 0.8 standard errors,
// below the rest, cut at 5 turns, which left 4 batches and ran on to 6.25; 2026-12-21).
// The head is kept when its mean differs from the rest's by at most 2 standard errors of
// the difference, the rest's from its batch means and the head's scaled from a batch's by
// the lengths (batch means of n samples vary as 1/n).
bool keep_head_within_noise(const std::vector<double>& x, size_t cut, int max_batches, int min_batch_size) {
  if (cut == 0) return false;
  const BatchMeans rest = batch_means(x, cut, max_batches, min_batch_size);
  const size_t batches = rest.means.size();
  if (batches < 2) return false;
  const double size = static_cast<double>((x.size() - cut) / batches);
  const double se = rest.sd * std::sqrt(size / static_cast<double>(cut) + 1.0 / static_cast<double>(batches));
  return std::abs(mean_of(x, 0, cut) - rest.mean) <= 2 * se;
}

}  // namespace

SteadyEstimate estimate_steady(const std::vector<double>& x, int max_batches, int min_batch_size) {
  SteadyEstimate e;
  if (x.size() < 10) {
    e.reason = "too short";
    return e;
  }
  if (std::all_of(x.begin(), x.end(), [](double v) { return v == 0; })) {
    e.reason = "no flow";
    return e;
  }
  const auto cut = mser5_truncation(x);
  if (!cut) {
    e.reason = "no steady state (still changing)";
    e.mean = mean_of(x, x.size() / 2, x.size());
    return e;
  }
  e.start = keep_head_within_noise(x, *cut, max_batches, min_batch_size) ? 0 : *cut;
  const size_t n = x.size() - e.start;
  e.mean = mean_of(x, e.start, x.size());
  if (e.mean == 0) {
    e.reason = "no flow";
    return e;
  }
  const BatchMeans b = batch_means(x, e.start, max_batches, min_batch_size);
  if (b.means.size() < 3) {
    e.reason = "too short";
    return e;
  }
  const auto& means = b.means;
  const int batches = static_cast<int>(means.size());
  const double m = b.mean;
  e.batches = batches;
  e.half_width = b.half_width;
  // Drift: the halves of the window differ by more than their noise allows. Their difference
  // has a standard deviation of about 2·sd/√batches ≈ 0.9 half-widths, so 3 half-widths is
  // beyond 3 sigma for white noise (few false alarms) and catches a steady trend.
  const size_t mid = e.start + n / 2;
  const double diff = mean_of(x, mid, x.size()) - mean_of(x, e.start, mid);
  const double scale = e.half_width > 0 ? e.half_width : 1e-300;
  e.drift = diff / scale;
  if (std::abs(e.drift) > 3.0) {
    e.reason = "drift (the steady window's halves differ beyond their confidence)";
    return e;
  }
  // Trend: the halves' test above measures the difference against the batch spread, which a
  // steady ramp inflates itself (a linear ramp gives about 1.9 half-widths at 8 batches, so
  // it passed: the full 360 mm section, 2026-12-20, rose from 4.1 to 6.7 g/rev over its
  // window and was "ok"). The slope of a line through the batch means is measured against
  // the scatter about that line instead, and counts when it is significant at 99 % and
  // moves the mean across the window by more than the interval (steady runs of 2026-12-20:
  // |t| <= 2.0; that ramp: t = 12.8).
  if (batches >= 4) {
    const double centre = (batches - 1) / 2.0;
    double sxx = 0, sxy = 0;
    for (int j = 0; j < batches; ++j) {
      sxx += (j - centre) * (j - centre);
      sxy += (j - centre) * (means[j] - m);
    }
    const double slope = sxy / sxx;
    double residual = 0;
    for (int j = 0; j < batches; ++j) residual += std::pow(means[j] - m - slope * (j - centre), 2);
    const double se = std::sqrt(residual / (batches - 2) / sxx);
    e.trend_t = se > 0 ? slope / se : (slope == 0 ? 0 : INFINITY);
    if (std::abs(e.trend_t) > t995(batches - 2) && std::abs(slope) * batches > e.half_width) {
      e.reason = fmt::format("drift (the steady window's mean moves by {:.3g} across it, beyond its interval)",
                             slope * batches);
      return e;
    }
  }
  e.steady = true;
  return e;
}

bool precise_enough(const SteadyEstimate& e, double target) {
  return e.steady && e.relative_half_width() <= target;
}

std::vector<double> increments_per_period(const std::vector<double>& times, const std::vector<double>& cumulative,
                                          double period) {
  std::vector<double> out;
  if (times.size() < 2 || period <= 0) return out;
  // Linear interpolation of the cumulative series at t0 + k·period.
  const auto at = [&](double t) {
    const auto it = std::lower_bound(times.begin(), times.end(), t);
    if (it == times.begin()) return cumulative.front();
    if (it == times.end()) return cumulative.back();
    const size_t j = static_cast<size_t>(it - times.begin());
    const double w = (t - times[j - 1]) / (times[j] - times[j - 1]);
    return cumulative[j - 1] + w * (cumulative[j] - cumulative[j - 1]);
  };
  double previous = at(times.front());
  for (double t = times.front() + period; t <= times.back() + 1e-12 * period; t += period) {
    const double now = at(t);
    out.push_back(now - previous);
    previous = now;
  }
  return out;
}

}  // namespace designer::metrics
