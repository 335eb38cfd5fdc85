// The histogram in its users' place: RunMetrics' (lvi_logger, lvi_sim) timing summary over a
// long random stream against exact nearest-rank percentiles of the same samples, within the
// bound documented in docs/RUNNING.md; jitter filled online and derived from the period buckets;
// a long run does not allocate per message and its summary does not depend on the run length
// for memory. (RunMetrics' own behaviour is in tests/tools/run_metrics_test.cc.)
#include "metrics/run_metrics.h"

#include "tests/common/alloc_counter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace lvi::tools {
namespace {

constexpr double kRel = 1.0 / 128.0;  // the histogram's relative bound

Limits OneJoint() {
  Limits l;
  l.q_min = {-1.0};
  l.q_max = {1.0};
  l.qd_max = {1.0};
  l.qdd_max = {std::numeric_limits<double>::infinity()};
  l.tau_max = {5.0};
  return l;
}

// A synthetic 1 kHz run: wall-clock periods around 1000 us with jitter and rare long gaps,
// latency and compute lognormal, solve a fraction of compute. Keeps the exact samples.
struct Stream {
  std::vector<double> period, latency, compute, solve, jitter;
};

Stream Feed(RunMetrics& m, int ticks, uint64_t seed, bool keep = true) {
  Stream out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> jit(0.0, 30.0);
  std::lognormal_distribution<double> lat(std::log(160.0), 0.3), comp(std::log(30.0), 0.5);
  std::uniform_real_distribution<double> frac(0.3, 0.9), u(0.0, 1.0);
  int64_t wall = 1700000000000000;
  int64_t last_cmd = 0;
  const double q = 0.0, qd = 0.0, tau = 0.0;
  for (int k = 0; k < ticks; ++k) {
    int64_t step = 1000 + static_cast<int64_t>(std::llround(jit(rng)));
    if (u(rng) < 1e-3) step += 20000;  // a scheduling hiccup
    wall += std::max<int64_t>(step, 1);
    StateView s;
    s.utime_us = 1000LL * k;
    s.seq = k;
    s.publish_wall_utime_us = wall;
    s.num_joints = 1;
    s.q_rad = &q;
    s.qd_rad_s = &qd;
    s.tau_nm = &tau;
    m.OnState(s, wall);
    const int64_t lat_us = std::llround(lat(rng));
    CommandView c;
    c.utime_us = 1000LL * k;
    c.seq = k;
    c.state_seq = k;
    c.session_id = 3;
    c.publish_wall_utime_us = wall + lat_us;
    c.num_joints = 1;
    c.tau_nm = &tau;
    m.OnCommand(c, wall + lat_us);
    if (k > 0 && keep) {
      const double p = static_cast<double>(c.publish_wall_utime_us - last_cmd);
      out.period.push_back(p);
      out.jitter.push_back(std::abs(p - 1000.0));
    }
    last_cmd = c.publish_wall_utime_us;
    if (keep) out.latency.push_back(static_cast<double>(lat_us));
    StatusView st;
    st.utime_us = c.utime_us;
    st.command_seq = k;
    st.state_seq = k;
    st.session_id = 3;
    st.scheme = "mtn";
    st.solver_status = "solved";
    st.iterations = 12;
    st.kkt_residual = 1e-9;
    st.tick_us = comp(rng);
    st.solve_us = st.tick_us * frac(rng);
    st.ee_error_m = 1e-6;
    if (keep) {
      out.compute.push_back(st.tick_us);
      out.solve.push_back(st.solve_us);
    }
    m.OnStatus(st, wall + lat_us);
  }
  m.Finish();
  return out;
}

double Exact(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double r = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  return v[static_cast<std::size_t>(std::max(1.0, r)) - 1];
}

void ExpectBound(const nlohmann::json& j, const std::vector<double>& v, const char* what, double abs_extra = 0.0) {
  const std::pair<const char*, double> ps[] = {{"p50", 50.0}, {"p90", 90.0}, {"p99", 99.0}, {"p999", 99.9}};
  for (const auto& [key, p] : ps) {
    const double x = Exact(v, p), est = j[key].get<double>();
    EXPECT_LE(std::abs(est - x), x * kRel + abs_extra) << what << " " << key << ": exact " << x << " est " << est;
  }
  EXPECT_EQ(j["max"].get<double>(), *std::max_element(v.begin(), v.end())) << what << " max is exact";
}

TEST(RunMetricsTiming, SummaryPercentilesWithinTheHistogramBound) {
  MetricsSettings ms;
  ms.rate_hz = 1000.0;
  RunMetrics m(OneJoint(), ms);
  const Stream s = Feed(m, 100000, 42);
  RunInfo info;
  info.rate_hz = 1000.0;
  const auto j = m.Summary(info);
  const auto& t = j["timing_us"];
  ExpectBound(t["period"], s.period, "period");
  ExpectBound(t["latency"], s.latency, "latency");
  ExpectBound(t["compute"], s.compute, "compute");
  ExpectBound(t["solve"], s.solve, "solve");
  EXPECT_EQ(j["period_jitter_us"]["source"], "online");
  ExpectBound(j["period_jitter_us"], s.jitter, "jitter (online)");
  EXPECT_EQ(j["period_jitter_us"]["nominal_period_us"].get<double>(), 1000.0);
  EXPECT_EQ(j["solver_iterations"]["p50"].get<double>(), 12.0);
}

TEST(RunMetricsTiming, JitterDerivedFromPeriodBucketsWhenTheRateComesLate) {
  RunMetrics m(OneJoint());  // rate unknown at construction
  const Stream s = Feed(m, 50000, 43);
  RunInfo info;
  info.rate_hz = 1000.0;
  const auto j = m.Summary(info);
  const auto& jit = j["period_jitter_us"];
  EXPECT_EQ(jit["source"], "period_buckets");
  // Each period moves by less than its bucket width (< period / 128) before the jitter buckets.
  const double pmax = *std::max_element(s.period.begin(), s.period.end());
  for (const auto& [key, p] : {std::pair<const char*, double>{"p50", 50.0}, {"p99", 99.0}, {"p999", 99.9}}) {
    const double x = Exact(s.jitter, p), est = jit[key].get<double>();
    // Periods with jitter j move by < (1000 + j) / 128 (their bucket width), so the order
    // statistic moves by < (1000 + x) / 128; the jitter histogram adds < (x + that) / 128.
    const double shift = (1000.0 + x) * kRel;
    EXPECT_LE(std::abs(est - x), shift + (x + shift) * kRel) << key << ": exact " << x << " est " << est;
    EXPECT_LE(est, pmax);
  }
  EXPECT_EQ(jit["max"].get<double>(), *std::max_element(s.jitter.begin(), s.jitter.end()));

  // Rate unknown everywhere: the nominal is the (estimated) median period.
  RunMetrics u(OneJoint());
  Feed(u, 2000, 44);
  const auto ju = u.Summary({});
  EXPECT_EQ(ju["period_jitter_us"]["source"], "period_buckets");
  EXPECT_NEAR(ju["period_jitter_us"]["nominal_period_us"].get<double>(), 1000.0, 1000.0 * kRel + 5.0);
}

TEST(RunMetricsTiming, LongRunsDoNotAllocatePerMessage) {
  MetricsSettings ms;
  ms.rate_hz = 1000.0;
  RunMetrics m(OneJoint(), ms);
  Feed(m, 100, 1);  // first status name seen (the one allowed allocation)
  test::ArmAllocCounter(true);
  Feed(m, 200000, 2, /*keep=*/false);
  test::ArmAllocCounter(false);
  EXPECT_EQ(test::AllocCount(), 0);
  EXPECT_EQ(m.Summary({})["timing_us"]["period"]["p50"].get<double>(), 1000.0);
}

TEST(RunMetricsTiming, ForgedStatusNamesCannotGrowTheMap) {
  RunMetrics m(OneJoint());
  std::string name;
  for (int k = 0; k < 1000; ++k) {
    name = "forged" + std::to_string(k);
    StatusView st;
    st.command_seq = k;
    st.state_seq = k;
    st.session_id = 1;
    st.scheme = "mtn";
    st.solver_status = name;
    m.OnStatus(st, 0);
  }
  EXPECT_EQ(m.solver_status_counts().size(), RunMetrics::kMaxSolverStatusNames + 1);
  int64_t total = 0;
  for (const auto& [k, v] : m.solver_status_counts()) total += v;
  EXPECT_EQ(total, 1000);
  EXPECT_EQ(m.solver_status_counts().at("(other)"), 1000 - static_cast<int64_t>(RunMetrics::kMaxSolverStatusNames));
}

}  // namespace
}  // namespace lvi::tools
