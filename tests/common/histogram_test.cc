// lvi::stats::Histogram: percentiles against exact nearest-rank percentiles of the sorted
// samples (within the stated bound), exact count/min/max/mean, edge cases (empty, one sample,
// NaN/Inf rejected, out-of-range values clamped), negative values, and no heap allocation in
// Add() / Summarize() (global operator new counted: alloc_counter.cc).
#include "common/stats/histogram.h"

#include "tests/common/alloc_counter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace lvi::stats {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The exact nearest-rank percentile: the ceil(p/100 * N)-th smallest (1-based, in [1, N]).
double ExactPercentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double r = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  const auto idx = static_cast<std::size_t>(std::max(1.0, r)) - 1;
  return v[std::min(idx, v.size() - 1)];
}

// The documented bound: estimate between 0 and x (inclusive of x), |est - x| < |x| / S for
// |x| >= 2^min_exponent, < w0 below it.
void ExpectWithinBound(const Histogram& h, double est, double x, const char* what, double p) {
  SCOPED_TRACE(testing::Message() << what << " p" << p << ": exact " << x << ", estimate " << est);
  const double err = std::abs(est - x);
  if (std::abs(x) >= h.lowest_log_value()) {
    EXPECT_LT(err, std::abs(x) * h.relative_error());
  } else {
    EXPECT_LT(err, h.absolute_resolution());
  }
  // Nearest zero: never overstates a magnitude.
  EXPECT_LE(std::abs(est), std::abs(x));
  EXPECT_TRUE(est == 0.0 || x == 0.0 || std::signbit(est) == std::signbit(x));
}

void CheckAgainstExact(const std::vector<double>& v, const char* what) {
  Histogram h;
  for (double x : v) ASSERT_TRUE(h.Add(x));
  ASSERT_EQ(h.count(), static_cast<int64_t>(v.size()));
  EXPECT_EQ(h.min(), *std::min_element(v.begin(), v.end())) << what;
  EXPECT_EQ(h.max(), *std::max_element(v.begin(), v.end())) << what;
  double sum = 0.0;
  for (double x : v) sum += x;
  EXPECT_DOUBLE_EQ(h.mean(), sum / static_cast<double>(v.size())) << what;
  for (double p : {0.0, 0.1, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 99.99, 100.0}) {
    ExpectWithinBound(h, h.Percentile(p), ExactPercentile(v, p), what, p);
  }
  const HistogramSummary s = h.Summarize();
  EXPECT_EQ(s.p50, h.Percentile(50.0)) << what;
  EXPECT_EQ(s.p90, h.Percentile(90.0)) << what;
  EXPECT_EQ(s.p99, h.Percentile(99.0)) << what;
  EXPECT_EQ(s.p999, h.Percentile(99.9)) << what;
  EXPECT_EQ(s.max, h.max()) << what;
  EXPECT_EQ(h.Percentile(100.0), h.max()) << what;  // the max bucket, clamped to the exact max
  EXPECT_EQ(h.Percentile(0.0), h.min()) << what;
}

TEST(Histogram, RandomTimingLikeDataWithinTheBound) {
  std::mt19937_64 rng(20261215);
  // Compute times: lognormal around 30 us with a heavy tail.
  std::lognormal_distribution<double> lognormal(std::log(30.0), 0.6);
  std::vector<double> v;
  for (int i = 0; i < 200000; ++i) v.push_back(lognormal(rng));
  for (int i = 0; i < 300; ++i) v.push_back(1e3 * lognormal(rng));  // scheduling hiccups, ms
  CheckAgainstExact(v, "lognormal");

  // Periods: integer microseconds around 1000 with jitter and a few long gaps.
  std::normal_distribution<double> normal(1000.0, 40.0);
  v.clear();
  for (int i = 0; i < 100000; ++i) v.push_back(std::round(normal(rng)));
  for (int i = 0; i < 50; ++i) v.push_back(std::round(76355.0 * (i + 1) / 50.0));
  CheckAgainstExact(v, "periods");

  // Exponential, with values down into the linear region (< 2^-7).
  std::exponential_distribution<double> expo(50.0);
  v.clear();
  for (int i = 0; i < 100000; ++i) v.push_back(expo(rng));
  CheckAgainstExact(v, "exponential");
}

TEST(Histogram, NegativeValuesKeepTheirOrderAndBound) {
  // Latency on a skewed clock can be negative: it goes into the mirrored buckets.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-500.0, 500.0);
  std::vector<double> v;
  for (int i = 0; i < 100000; ++i) v.push_back(uni(rng));
  CheckAgainstExact(v, "uniform [-500, 500]");
  std::normal_distribution<double> normal(-3.0, 1.0);
  v.clear();
  for (int i = 0; i < 50000; ++i) v.push_back(normal(rng));
  CheckAgainstExact(v, "all negative");

  Histogram h;
  h.Add(-2.0);
  h.Add(-1.0);
  h.Add(0.0);
  h.Add(1.0);
  EXPECT_EQ(h.Percentile(25.0), -2.0);
  EXPECT_EQ(h.Percentile(50.0), -1.0);
  EXPECT_EQ(h.Percentile(75.0), 0.0);
  EXPECT_EQ(h.Percentile(100.0), 1.0);
  EXPECT_FALSE(std::signbit(h.Representative(h.Index(-1e-9))));  // no -0.0 in summaries
}

TEST(Histogram, BucketsAreOrderedAndHoldTheirValues) {
  Histogram h;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> expo(-30.0, 30.0);
  std::vector<double> v;
  for (int i = 0; i < 20000; ++i) {
    const double m = std::exp2(expo(rng));
    v.push_back(i % 2 ? m : -m);
  }
  v.push_back(0.0);
  std::sort(v.begin(), v.end());
  for (std::size_t i = 1; i < v.size(); ++i) EXPECT_LE(h.Index(v[i - 1]), h.Index(v[i])) << v[i - 1] << " " << v[i];
  for (double x : v) {
    const std::size_t i = h.Index(x);
    ASSERT_LT(i, h.bucket_count());
    const double rep = h.Representative(i);
    if (std::abs(x) < h.clamp_value()) ExpectWithinBound(h, rep, x, "bucket", 0.0);
  }
}

TEST(Histogram, BoundaryValuesAreExact) {
  // Like the nearest-rank test of the logger: integers below 256 are bucket boundaries.
  Histogram h;
  for (int i = 100; i >= 1; --i) h.Add(i);
  EXPECT_EQ(h.Percentile(50.0), 50.0);
  EXPECT_EQ(h.Percentile(99.0), 99.0);
  EXPECT_EQ(h.max(), 100.0);
  EXPECT_EQ(h.Percentile(1.0), 1.0);
  for (double x : {0.0, 1.0, 199.0, 237.0, 255.0, 500.0, 1000.0, 1024.0, 0.5, 0.25, 0.0078125}) {
    EXPECT_EQ(h.Representative(h.Index(x)), x) << x;
  }
  // Off a boundary: 1234 lies in [1232, 1240).
  EXPECT_EQ(h.Representative(h.Index(1234.0)), 1232.0);
  EXPECT_EQ(h.Representative(h.Index(-1234.0)), -1232.0);
}

TEST(Histogram, EmptyHistogramReportsNothing) {
  Histogram h;
  EXPECT_TRUE(h.empty());
  EXPECT_EQ(h.count(), 0);
  EXPECT_TRUE(std::isnan(h.min()));
  EXPECT_TRUE(std::isnan(h.max()));
  EXPECT_TRUE(std::isnan(h.mean()));
  EXPECT_TRUE(std::isnan(h.Percentile(50.0)));
  const HistogramSummary s = h.Summarize();
  EXPECT_EQ(s.count, 0);
  EXPECT_TRUE(std::isnan(s.p50) && std::isnan(s.p99) && std::isnan(s.p999) && std::isnan(s.max));
  EXPECT_EQ(Histogram::NearestRank(50.0, 0), 0);
}

TEST(Histogram, OneSampleIsEveryPercentile) {
  for (double x : {123.456, -0.003, 7e-9, 1e7}) {
    Histogram h;
    h.Add(x);
    const HistogramSummary s = h.Summarize();
    EXPECT_EQ(s.count, 1);
    // The bucket estimate is clamped to [min, max] = [x, x]: exact.
    EXPECT_EQ(s.p50, x);
    EXPECT_EQ(s.p90, x);
    EXPECT_EQ(s.p99, x);
    EXPECT_EQ(s.p999, x);
    EXPECT_EQ(s.min, x);
    EXPECT_EQ(s.max, x);
    EXPECT_EQ(s.mean, x);
  }
}

TEST(Histogram, NonFiniteSamplesAreRejectedAndCounted) {
  Histogram h;
  EXPECT_TRUE(h.Add(3.0));
  EXPECT_FALSE(h.Add(kNaN));
  EXPECT_FALSE(h.Add(kInf));
  EXPECT_FALSE(h.Add(-kInf));
  EXPECT_FALSE(h.Add(kNaN, 5));
  EXPECT_TRUE(h.Add(1.0));
  EXPECT_EQ(h.count(), 2);
  EXPECT_EQ(h.rejected(), 8);
  EXPECT_EQ(h.min(), 1.0);
  EXPECT_EQ(h.max(), 3.0);
  EXPECT_EQ(h.mean(), 2.0);
  EXPECT_EQ(h.Summarize().rejected, 8);
}

TEST(Histogram, ValuesBeyondTheRangeAreClampedAndCounted) {
  Histogram h;  // clamps from 2^24 = 16 777 216
  EXPECT_EQ(h.clamp_value(), 16777216.0);
  h.Add(10.0);
  h.Add(20.0);
  EXPECT_TRUE(h.Add(1e9));
  EXPECT_TRUE(h.Add(2e9));
  EXPECT_TRUE(h.Add(-5e8));
  EXPECT_TRUE(h.Add(-6e8));
  EXPECT_EQ(h.count(), 6);
  EXPECT_EQ(h.clamped(), 4);
  EXPECT_EQ(h.min(), -6e8);  // min, max and mean keep the real values
  EXPECT_EQ(h.max(), 2e9);
  EXPECT_DOUBLE_EQ(h.mean(), (10.0 + 20.0 + 1e9 + 2e9 - 5e8 - 6e8) / 6.0);
  EXPECT_EQ(h.Percentile(10.0), -6e8);         // rank 1: the exact min
  EXPECT_EQ(h.Percentile(30.0), -16777216.0);  // rank 2 (-5e8): a bound, "at most -2^24"
  EXPECT_EQ(h.Percentile(50.0), 10.0);
  EXPECT_EQ(h.Percentile(60.0), 20.0);
  EXPECT_EQ(h.Percentile(80.0), 16777216.0);   // rank 5 (1e9): "at least 2^24"
  EXPECT_EQ(h.Percentile(100.0), 2e9);         // rank N: the exact max
  EXPECT_EQ(h.Summarize().clamped, 4);
  // Just below the clamp value: still log-linear, within the bound.
  Histogram g;
  g.Add(16777215.0);
  g.Add(16777215.0);
  g.Add(1.0);
  EXPECT_EQ(g.clamped(), 0);
  ExpectWithinBound(g, g.Representative(g.Index(16777215.0)), 16777215.0, "below clamp", 0.0);
}

TEST(Histogram, WeightedAddEqualsRepeatedAdd) {
  Histogram a, b;
  for (int i = 0; i < 7; ++i) a.Add(42.5);
  a.Add(-3.0);
  b.Add(42.5, 7);
  b.Add(-3.0, 1);
  b.Add(99.0, 0);  // nothing
  const HistogramSummary sa = a.Summarize(), sb = b.Summarize();
  EXPECT_EQ(sa.count, sb.count);
  EXPECT_EQ(sa.p50, sb.p50);
  EXPECT_EQ(sa.p999, sb.p999);
  EXPECT_EQ(sa.min, sb.min);
  EXPECT_EQ(sa.max, sb.max);
  EXPECT_EQ(sa.mean, sb.mean);
  int64_t total = 0;
  double last = -kInf;
  b.ForEachBucket([&](double value, int64_t n) {
    EXPECT_GT(value, last);
    last = value;
    total += n;
  });
  EXPECT_EQ(total, 8);
}

TEST(Histogram, ResetForgetsEverySample) {
  Histogram h;
  h.Add(5.0);
  h.Add(kNaN);
  h.Reset();
  EXPECT_EQ(h.count(), 0);
  EXPECT_EQ(h.rejected(), 0);
  EXPECT_TRUE(std::isnan(h.Percentile(50.0)));
  h.Add(2.0);
  EXPECT_EQ(h.Percentile(50.0), 2.0);
}

TEST(Histogram, SettingsAreCheckedAndSizeIsFixed) {
  EXPECT_THROW(Histogram(HistogramSettings{0, -7, 24}), std::invalid_argument);
  EXPECT_THROW(Histogram(HistogramSettings{7, 10, 10}), std::invalid_argument);
  EXPECT_THROW(Histogram(HistogramSettings{7, -61, 24}), std::invalid_argument);
  try {
    Histogram(HistogramSettings{17, -7, 24});
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected sub_bucket_bits in [1, 16], got 17"), std::string::npos);
  }
  Histogram h;
  EXPECT_EQ(h.bucket_count(), 2u * (128u + 31u * 128u + 1u));
  EXPECT_EQ(h.memory_bytes(), h.bucket_count() * 8u);
  EXPECT_DOUBLE_EQ(h.relative_error(), 1.0 / 128.0);
  // A coarser histogram keeps its own, looser bound.
  Histogram coarse(HistogramSettings{4, -3, 10});
  std::mt19937_64 rng(11);
  std::lognormal_distribution<double> lognormal(std::log(30.0), 1.0);
  std::vector<double> v;
  for (int i = 0; i < 10000; ++i) {
    v.push_back(lognormal(rng));
    coarse.Add(v.back());
  }
  for (double p : {50.0, 90.0, 99.0}) {
    const double x = ExactPercentile(v, p), est = coarse.Percentile(p);
    if (x < coarse.clamp_value()) {
      EXPECT_LT(std::abs(est - x), x / 16.0) << p;
    }
  }
}

TEST(Histogram, AddAndSummarizeDoNotAllocate) {
  Histogram h;  // allocates here, once
  std::mt19937_64 rng(5);
  std::lognormal_distribution<double> lognormal(std::log(30.0), 2.0);
  std::vector<double> v(100000);
  for (double& x : v) x = lognormal(rng);
  v[10] = kNaN;
  v[20] = 1e12;
  v[30] = -4.0;
  test::ArmAllocCounter(true);
  for (double x : v) h.Add(x);
  const HistogramSummary s = h.Summarize();
  const double p = h.Percentile(99.0);
  test::ArmAllocCounter(false);
  EXPECT_EQ(test::AllocCount(), 0);
  EXPECT_EQ(s.count, 99999);
  EXPECT_EQ(s.p99, p);
  // The counter works: a vector allocation is seen.
  test::ArmAllocCounter(true);
  std::vector<double> grow;
  grow.push_back(1.0);
  test::ArmAllocCounter(false);
  EXPECT_GE(test::AllocCount(), 1);
}

TEST(Histogram, SameInputsGiveBitIdenticalSummaries) {
  auto run = []() {
    Histogram h;
    std::mt19937_64 rng(99);
    std::lognormal_distribution<double> lognormal(std::log(100.0), 1.0);
    for (int i = 0; i < 50000; ++i) h.Add(lognormal(rng));
    return h.Summarize();
  };
  const HistogramSummary a = run(), b = run();
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0);
}

}  // namespace
}  // namespace lvi::stats
