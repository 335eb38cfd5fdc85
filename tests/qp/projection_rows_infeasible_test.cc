// The projection method's Farkas infeasibility test with one-sided inequality rows (the
// obstacle rows' shape: a- finite, a+ = +inf, or the mirror), and the library's one status
// rule (qp/status.h, StatusFromResidual).
//
// Oracle, independent of the solver: the box is [-1, 1]^n, so max over the box of A_k x is
// sum_i |A_ki|. A row A_k x >= sum_i |A_ki| + delta (delta > 0) has no point in the box at all:
// infeasible by construction, whatever J and d are. A row A_k x >= A_k x0 - delta with x0 in
// the box and d = J x0 is met by x0: feasible by construction.
//
// In the lifted LVI (qp/row_lift.h) a one-sided row is a slack with one infinite bound. The
// certificate's rounding margin once used max(|lo|, |hi|) of every variable (= +inf for that
// slack), so no certificate could hold and these QPs ran to the 10 000-iteration cap (what the
// obstacle scenarios' infeasible ticks did).
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "qp/pc_solver.h"
#include "qp/status.h"

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The stated bound, as pc_infeasible_test's: 2000 iterations (~180 us at ~90 ns per
// iteration), inside the 200 us a tick may take; the cap is 10 000.
constexpr int kBound = 2000;

struct RowQp {
  QpProblem qp;
  Eigen::VectorXd x0;
};

// n in [3, 7], m in [1, min(3, n - 2)], r = 1 or 2 rows (limits set by the caller), box
// [-1, 1]^n, d = J x0 for a random x0 inside the box.
RowQp MakeRowQp(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = std::uniform_int_distribution<int>(3, 7)(rng);
  const int m = std::uniform_int_distribution<int>(1, std::min(3, n - 2))(rng);
  const int r = std::uniform_int_distribution<int>(1, 2)(rng);
  RowQp g{QpProblem(n, m, r), Eigen::VectorXd(n)};
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = u(rng);
  g.qp.W = a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) g.qp.b[i] = u(rng);
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j) g.qp.J(k, j) = u(rng);
  for (int i = 0; i < n; ++i) g.x0[i] = 0.9 * u(rng);
  g.qp.d = g.qp.J * g.x0;
  g.qp.xi_lower.setConstant(-1.0);
  g.qp.xi_upper.setConstant(1.0);
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < n; ++j) g.qp.A(k, j) = u(rng);
  return g;
}

// delta in [1e-3, 1], log-uniform.
double Delta(std::mt19937& rng) {
  return std::pow(10.0, std::uniform_real_distribution<double>(-3.0, 0.0)(rng));
}

TEST(ProjectionRowsInfeasibleTest, OneSidedRowBeyondTheBoxEndsInfeasibleBeforeTheCap) {
  std::mt19937 rng(2026);
  int worst = 0;
  for (int t = 0; t < 200; ++t) {
    const bool lower_side = t % 2 == 0;
    RowQp g = MakeRowQp(rng);
    QpProblem& qp = g.qp;
    for (int k = 0; k < qp.r(); ++k) {
      const double reach = qp.A.row(k).cwiseAbs().sum();  // max of |A_k x| over the box
      // Row 0 out of the box's reach; any further row met by x0 (so row 0 decides).
      const double delta = Delta(rng);
      const double ax0 = qp.A.row(k).dot(g.x0);
      if (lower_side) {
        qp.a_lower[k] = k == 0 ? reach + delta : ax0 - delta;
        qp.a_upper[k] = kInf;
      } else {
        qp.a_lower[k] = -kInf;
        qp.a_upper[k] = k == 0 ? -reach - delta : ax0 + delta;
      }
    }
    PcSolver dut(qp.n(), qp.m(), qp.r(), PcSettings());
    const Info& info = dut.Solve(qp);
    EXPECT_EQ(info.status, Status::kInfeasible) << "QP " << t << (lower_side ? " lower" : " upper");
    EXPECT_LE(info.iterations, kBound) << "QP " << t;
    EXPECT_TRUE(dut.x().allFinite());
    EXPECT_TRUE((dut.x().array() >= -1.0).all() && (dut.x().array() <= 1.0).all()) << "QP " << t;
    worst = std::max(worst, info.iterations);
  }
  RecordProperty("max_iterations", worst);
  std::printf("one-sided infeasible rows: max %d iterations to the certificate\n", worst);
}

TEST(ProjectionRowsInfeasibleTest, FeasibleOneSidedRowsAreNeverReportedInfeasible) {
  std::mt19937 rng(2027);
  PcSettings s;
  s.max_iterations = 3000;  // the claim is about the status, not convergence
  int flagged = 0;
  for (int t = 0; t < 200; ++t) {
    const bool lower_side = t % 2 == 0;
    RowQp g = MakeRowQp(rng);
    QpProblem& qp = g.qp;
    for (int k = 0; k < qp.r(); ++k) {
      const double ax0 = qp.A.row(k).dot(g.x0);
      // delta down to 0: x0 on the row's boundary (the row may be active at the optimum).
      const double delta = t % 3 == 0 ? 0.0 : Delta(rng);
      qp.a_lower[k] = lower_side ? ax0 - delta : -kInf;
      qp.a_upper[k] = lower_side ? kInf : ax0 + delta;
    }
    PcSolver dut(qp.n(), qp.m(), qp.r(), s);
    flagged += dut.Solve(qp).status == Status::kInfeasible;
    QpProblem q2 = qp;  // warm: a perturbed second solve
    q2.b *= 1.1;
    flagged += dut.Solve(q2).status == Status::kInfeasible;
  }
  EXPECT_EQ(flagged, 0);
}

// The rule, as status.h states it (the oracle is that sentence).
TEST(StatusRuleTest, ResidualToStatusAtTheBoundaries) {
  EXPECT_EQ(StatusFromResidual(1e-9, 1e-9, 1e-6), Status::kSolved);
  EXPECT_EQ(StatusFromResidual(0.0, 1e-9, 1e-6), Status::kSolved);
  EXPECT_EQ(StatusFromResidual(std::nextafter(1e-9, 1.0), 1e-9, 1e-6), Status::kInaccurate);
  EXPECT_EQ(StatusFromResidual(1e-6, 1e-9, 1e-6), Status::kInaccurate);
  EXPECT_EQ(StatusFromResidual(std::nextafter(1e-6, 1.0), 1e-9, 1e-6), Status::kMaxIterations);
  EXPECT_EQ(StatusFromResidual(std::nan(""), 1e-9, 1e-6), Status::kMaxIterations);
  EXPECT_EQ(StatusFromResidual(kInf, 1e-9, 1e-6), Status::kMaxIterations);
  // tolerance <= 0: never solved (the certificate's downgrade of an answer it did not pass).
  EXPECT_EQ(StatusFromResidual(0.0, -1.0, 1e-6), Status::kInaccurate);
  EXPECT_EQ(StatusFromResidual(1e-3, -1.0, 1e-6), Status::kMaxIterations);
}

}  // namespace
}  // namespace lvi::qp
