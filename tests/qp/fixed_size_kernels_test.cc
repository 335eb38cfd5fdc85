// The compile-time-size paths of the active-set solver's kernels (qp/dense_kernels.h:
// WithFixedSize dispatches the KKT factorisation and back-solve on the free count, Residual on
// n, for sizes 1..8) give the same bits as the runtime-size path, and the input gate's
// finiteness test (qp/all_finite.h) is std::isfinite's.
//
// Oracle for the kernels: the same QP padded with three decoupled free variables (W block I,
// b = 0, zero columns in J, box [-1, 1]: their optimum is 0 and they add only exact zeros to
// every sum) has n + 3 > 8 variables and a free count above 8 whenever the original's is above
// 5, so LviSolver solves it on the runtime-size path. Both solvers see the same warm-started
// sequence; every answer's first n entries, y, status and iteration count must be identical,
// and each solved answer must pass the LVI residual written from its definition
// (qp_test_util.h), so agreement is not agreement on a wrong answer.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "qp/all_finite.h"
#include "qp/lvi_solver.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

constexpr int kPad = 3;

QpProblem Padded(const QpProblem& qp) {
  const int n = qp.n(), m = qp.m();
  QpProblem p(n + kPad, m);
  p.W.setIdentity();
  p.W.topLeftCorner(n, n) = qp.W;
  p.b.head(n) = qp.b;
  p.J.leftCols(n) = qp.J;
  p.d = qp.d;
  p.xi_lower.setConstant(-1.0);
  p.xi_upper.setConstant(1.0);
  p.xi_lower.head(n) = qp.xi_lower;
  p.xi_upper.head(n) = qp.xi_upper;
  return p;
}

bool SameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b, int count) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(count)) == 0;
}

TEST(FixedSizeKernelsTest, FixedSizePathsAreTheRuntimePathBitForBit) {
  Settings s;
  s.time_cap_us = 0.0;  // no CPU-time-dependent stop: both runs deterministic
  int solved = 0, ticks = 0, with_bounds = 0;
  for (int n = 1; n <= 8; ++n) {
    for (int m = 0; m < n && m <= 3; ++m) {
      for (int seed = 0; seed < 3; ++seed) {
        std::mt19937 rng(static_cast<unsigned>(1000 * n + 100 * m + seed));
        testing::KnownQp k = testing::MakeKnownQp(rng, n, m, 1e2, (n + 1) / 3, n / 3, 0);
        if (seed == 2) k.qp.W.setIdentity();  // D = 1: the scaling's unit path
        LviSolver small(n, m, s), large(n + kPad, m, s);
        std::normal_distribution<double> noise(0.0, 0.3);
        for (int t = 0; t < 12; ++t) {
          QpProblem qp = k.qp;
          for (int i = 0; i < n; ++i) qp.b[i] += noise(rng);
          for (int e = 0; e < m; ++e) qp.d[e] += 0.1 * noise(rng);
          const QpProblem pad = Padded(qp);
          const Info a = small.Solve(qp);
          const Info b = large.Solve(pad);
          ++ticks;
          ASSERT_EQ(a.status, b.status) << "n " << n << " m " << m << " seed " << seed << " tick " << t;
          ASSERT_EQ(a.iterations, b.iterations) << "n " << n << " m " << m << " tick " << t;
          ASSERT_TRUE(SameBits(small.x(), large.x(), n)) << "n " << n << " m " << m << " tick " << t;
          ASSERT_TRUE(SameBits(small.y(), large.y(), m)) << "n " << n << " m " << m << " tick " << t;
          for (int i = n; i < n + kPad; ++i) ASSERT_EQ(large.x()[i], 0.0);
          if (a.status == Status::kSolved) {
            ++solved;
            with_bounds += a.active_bounds > 0;
            EXPECT_LE(testing::LviResidual(qp, small.x(), small.y()), 1e-8)
                << "n " << n << " m " << m << " tick " << t;
          }
        }
      }
    }
  }
  // The sequence exercised what it is for: mostly solved ticks, many with active bounds.
  EXPECT_GE(solved, ticks * 3 / 4);
  EXPECT_GE(with_bounds, solved / 4);
}

TEST(FixedSizeKernelsTest, AllFiniteIsIsfiniteAtEveryPositionAndLength) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double signalling = std::numeric_limits<double>::signaling_NaN();
  const double specials[] = {nan,
                             -nan,
                             signalling,
                             kInf,
                             -kInf,
                             std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::denorm_min(),
                             -std::numeric_limits<double>::denorm_min(),
                             std::numeric_limits<double>::min(),
                             0.0,
                             -0.0,
                             1.0,
                             -1e300};
  // Also a NaN with every mantissa bit set and one with only the top one.
  double all_ones = 0.0, top_only = 0.0;
  const std::uint64_t ones = 0xffffffffffffffffULL, top = 0x7ff8000000000000ULL;
  std::memcpy(&all_ones, &ones, sizeof ones);
  std::memcpy(&top_only, &top, sizeof top);
  std::vector<double> values(std::begin(specials), std::end(specials));
  values.push_back(all_ones);
  values.push_back(top_only);
  int checked_false = 0;
  for (long len = 1; len <= 21; ++len) {
    for (long pos = 0; pos < len; ++pos) {
      for (double v : values) {
        std::vector<double> a(static_cast<size_t>(len), 0.5);
        a[static_cast<size_t>(pos)] = v;
        const bool expect = std::isfinite(v);
        ASSERT_EQ(AllFinite(a.data(), len), expect) << "len " << len << " pos " << pos << " value " << v;
        checked_false += !expect;
      }
    }
  }
  EXPECT_TRUE(AllFinite(nullptr, 0));
  EXPECT_GT(checked_false, 0);
}

}  // namespace
}  // namespace lvi::qp
