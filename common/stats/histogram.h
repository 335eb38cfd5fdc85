#pragma once
// Fixed-memory streaming statistics: a log-linear (HDR-style) histogram with exact count, min,
// max and mean, for timing samples of runs of any length (the controller's and the logger's
// summaries). Header-only; no LCM, no clock.
//
// Buckets. With S = 2^sub_bucket_bits sub-buckets per octave, a magnitude m = |v| falls in
//   [0, 2^min_exponent)                 linear buckets of width w0 = 2^(min_exponent - bits)
//   [2^e, 2^(e+1)), e in [min_exponent, max_exponent)
//                                       S buckets of width 2^e / S (log-linear)
//   [2^max_exponent, inf)               one overflow bucket ("clamped")
// and negative values fill a mirror image of these buckets, so the buckets cover the whole real
// line in order. Defaults (bits 7, exponents -7 and 24): S = 128, relative bucket width < 1/128
// = 0.78 % from 2^-7 = 0.0078 to 2^24 = 16.8e6 (in microseconds: 7.8 ns to 16.8 s), absolute
// width 6.1e-5 below 0.0078; 2 x 4097 counters of 8 bytes = 65.5 kB, allocated (and written, so
// resident) once in the constructor. Add() never allocates and takes O(1).
//
// Accuracy. Count, min and max are exact over every accepted sample (clamped ones included,
// with their real value); mean is sum / count of those values in double precision. A
// percentile is the nearest-rank one, the ceil(p/100 * N)-th smallest sample (N = count),
// estimated as the boundary of its bucket nearest zero, then clamped to [min, max] (rank 1 and
// rank N are the exact min and max). So for the true nearest-rank value x:
//   2^min_exponent <= |x| < 2^max_exponent:  |estimate - x| < |x| / S   (estimate between 0 and x)
//   |x| < 2^min_exponent:                    |estimate - x| < w0
//   |x| >= 2^max_exponent (clamped):         estimate = +-2^max_exponent (a bound, not a value)
// Values on a bucket boundary are exact: with the defaults, every integer below 256, every even
// integer below 512, every multiple of 4 below 1024, etc.
//
// Bad input. NaN and +-Inf are rejected: not recorded, counted in rejected(), Add() returns
// false. |v| >= 2^max_exponent is recorded in the overflow bucket and counted in clamped().

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace lvi::stats {

struct HistogramSettings {
  int sub_bucket_bits = 7;  // S = 2^bits sub-buckets per octave; relative error < 2^-bits. [1, 16]
  int min_exponent = -7;    // log-linear from 2^min_exponent (linear below). [-60, 60]
  int max_exponent = 24;    // clamped from 2^max_exponent. (min_exponent, 60]
};

// The summary most callers want (Percentile at 50, 90, 99, 99.9).
struct HistogramSummary {
  int64_t count = 0;     // accepted samples (clamped ones included)
  int64_t rejected = 0;  // NaN / Inf samples, not recorded
  int64_t clamped = 0;   // |v| >= 2^max_exponent
  // The rest is NaN when count == 0. min, max, mean are exact; the percentiles are estimates.
  double min = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  double mean = std::numeric_limits<double>::quiet_NaN();
  double p50 = std::numeric_limits<double>::quiet_NaN();
  double p90 = std::numeric_limits<double>::quiet_NaN();
  double p99 = std::numeric_limits<double>::quiet_NaN();
  double p999 = std::numeric_limits<double>::quiet_NaN();
};

class Histogram {
 public:
  // Throws std::invalid_argument naming the setting when out of range. Allocates all buckets.
  explicit Histogram(const HistogramSettings& s = {}) : settings_(s) {
    if (s.sub_bucket_bits < 1 || s.sub_bucket_bits > 16) {
      throw std::invalid_argument("histogram: expected sub_bucket_bits in [1, 16], got " +
                                  std::to_string(s.sub_bucket_bits));
    }
    if (s.min_exponent < -60 || s.min_exponent > 60) {
      throw std::invalid_argument("histogram: expected min_exponent in [-60, 60], got " +
                                  std::to_string(s.min_exponent));
    }
    if (s.max_exponent <= s.min_exponent || s.max_exponent > 60) {
      throw std::invalid_argument("histogram: expected max_exponent in (min_exponent = " +
                                  std::to_string(s.min_exponent) + ", 60], got " +
                                  std::to_string(s.max_exponent));
    }
    sub_ = int64_t{1} << s.sub_bucket_bits;
    low_ = std::ldexp(1.0, s.min_exponent);
    high_ = std::ldexp(1.0, s.max_exponent);
    w0_ = std::ldexp(1.0, s.min_exponent - s.sub_bucket_bits);
    half_ = static_cast<std::size_t>(sub_ + (s.max_exponent - s.min_exponent) * sub_ + 1);
    counts_.assign(2 * half_, 0);  // written, hence resident from here on
  }

  // Records one sample. Never allocates. Returns false (and counts it) for NaN / Inf.
  bool Add(double v) { return Add(v, 1); }

  // Records `n` >= 1 samples of value v (n < 1: nothing). Never allocates.
  bool Add(double v, int64_t n) {
    if (n < 1) return true;
    if (!std::isfinite(v)) {
      rejected_ += n;
      return false;
    }
    if (std::abs(v) >= high_) clamped_ += n;
    counts_[Index(v)] += static_cast<uint64_t>(n);
    if (count_ == 0) {
      min_ = max_ = v;
    } else {
      min_ = std::min(min_, v);
      max_ = std::max(max_, v);
    }
    count_ += n;
    sum_ += v * static_cast<double>(n);
    return true;
  }

  // Forgets every sample (keeps the buckets allocated).
  void Reset() {
    std::fill(counts_.begin(), counts_.end(), 0);
    count_ = rejected_ = clamped_ = 0;
    min_ = max_ = sum_ = 0.0;
  }

  int64_t count() const { return count_; }
  int64_t rejected() const { return rejected_; }
  int64_t clamped() const { return clamped_; }
  bool empty() const { return count_ == 0; }
  double min() const { return count_ ? min_ : kNaN; }
  double max() const { return count_ ? max_ : kNaN; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : kNaN; }

  // Nearest-rank percentile estimate, p in [0, 100] (outside: clamped to it); NaN when empty.
  double Percentile(double p) const {
    if (count_ == 0) return kNaN;
    const int64_t rank = NearestRank(p, count_);
    if (rank == 1) return min_;  // the smallest and the largest sample are known exactly
    if (rank == count_) return max_;
    int64_t seen = 0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      seen += static_cast<int64_t>(counts_[i]);
      if (seen >= rank) return std::clamp(Representative(i), min_, max_);
    }
    return max_;  // not reached: the counts add up to count_
  }

  HistogramSummary Summarize() const {
    HistogramSummary s;
    s.count = count_;
    s.rejected = rejected_;
    s.clamped = clamped_;
    if (count_ == 0) return s;
    s.min = min_;
    s.max = max_;
    s.mean = mean();
    s.p50 = Percentile(50.0);
    s.p90 = Percentile(90.0);
    s.p99 = Percentile(99.0);
    s.p999 = Percentile(99.9);
    return s;
  }

  // Calls f(value, count) for every non-empty bucket in increasing order of value, value being
  // the bucket's representative (its boundary nearest zero; +-2^max_exponent for overflow).
  template <class F>
  void ForEachBucket(F&& f) const {
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      if (counts_[i] != 0) f(Representative(i), static_cast<int64_t>(counts_[i]));
    }
  }

  // 1-based nearest rank of percentile p among n samples: ceil(p/100 * n) within [1, n].
  static int64_t NearestRank(double p, int64_t n) {
    if (n <= 0) return 0;
    if (!(p > 0.0)) return 1;  // p <= 0 or NaN
    if (p >= 100.0) return n;
    const double r = std::ceil(p / 100.0 * static_cast<double>(n));
    return std::clamp<int64_t>(static_cast<int64_t>(r), 1, n);
  }

  const HistogramSettings& settings() const { return settings_; }
  double relative_error() const { return 1.0 / static_cast<double>(sub_); }  // 2^-bits
  double absolute_resolution() const { return w0_; }   // bucket width below 2^min_exponent
  double lowest_log_value() const { return low_; }     // 2^min_exponent
  double clamp_value() const { return high_; }         // 2^max_exponent
  std::size_t bucket_count() const { return counts_.size(); }
  std::size_t memory_bytes() const { return counts_.size() * sizeof(uint64_t); }

  // The bucket of v (finite) and its representative; public for tests.
  std::size_t Index(double v) const {
    const std::size_t mi = MagnitudeIndex(std::abs(v));
    return v < 0.0 ? half_ - 1 - mi : half_ + mi;
  }
  double Representative(std::size_t i) const {
    if (i >= half_) return MagnitudeLow(i - half_);
    const double m = MagnitudeLow(half_ - 1 - i);
    return m == 0.0 ? 0.0 : -m;  // no -0.0 in summaries
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  // m finite, >= 0.
  std::size_t MagnitudeIndex(double m) const {
    if (m >= high_) return half_ - 1;
    if (m < low_) {
      // Linear region: floor(m / w0), exact (w0 is a power of two), < sub_.
      return static_cast<std::size_t>(std::min<int64_t>(static_cast<int64_t>(m / w0_), sub_ - 1));
    }
    int exp2 = 0;
    const double f = std::frexp(m, &exp2);  // m = f * 2^exp2, f in [0.5, 1)
    const int e = exp2 - 1;                 // m in [2^e, 2^(e+1))
    // (2f - 1) * S is exact: 2f in [1, 2), minus 1 exact (Sterbenz), times a power of two.
    const int64_t sub = std::min<int64_t>(static_cast<int64_t>((2.0 * f - 1.0) * static_cast<double>(sub_)),
                                          sub_ - 1);
    return static_cast<std::size_t>(sub_ + (e - settings_.min_exponent) * sub_ + sub);
  }

  double MagnitudeLow(std::size_t mi) const {
    const auto i = static_cast<int64_t>(mi);
    if (i < sub_) return static_cast<double>(i) * w0_;
    if (mi == half_ - 1) return high_;
    const int64_t octave = (i - sub_) / sub_;
    const int64_t sub = (i - sub_) % sub_;
    const int e = settings_.min_exponent + static_cast<int>(octave);
    return std::ldexp(1.0 + static_cast<double>(sub) / static_cast<double>(sub_), e);
  }

  HistogramSettings settings_;
  int64_t sub_ = 0;
  double low_ = 0.0, high_ = 0.0, w0_ = 0.0;
  std::size_t half_ = 0;  // buckets per sign
  std::vector<uint64_t> counts_;
  int64_t count_ = 0, rejected_ = 0, clamped_ = 0;
  double min_ = 0.0, max_ = 0.0, sum_ = 0.0;
};

}  // namespace lvi::stats
