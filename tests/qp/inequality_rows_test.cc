// General inequality rows a- <= A x <= a+ in LviSolver (discrete), PcSolver (projection) and
// QpSolver, against an enumerated reference (testing::EnumerateMinimum, tests/qp/qp_judge.h): for a
// strictly convex QP the minimiser is the equality-constrained minimiser of some active set (each
// bound / row side at equality or not) that is feasible, and no feasible equality-constrained
// minimiser has a lower objective; so enumerating all active sets (3^(n + r) for small n, r) and
// keeping the feasible candidate of least objective gives x* exactly, and "no feasible candidate"
// means infeasible.
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/certificate.h"
#include "qp/lvi_solver.h"
#include "qp/pc_solver.h"
#include "qp/qp_solver.h"
#include "qp/row_lift.h"
#include "tests/qp/qp_judge.h"

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The reference of the file comment (feasibility to 1e-9 (1 + max|x|), limits at 1e20 absent).
using testing::EnumerateMinimum;

// A random QP with rows: W SPD, box around x0, m equality rows through x0, r rows with bounds
// placed around A x0 so that some are active at the optimum and some are not; some one-sided.
QpProblem RandomRowQp(std::mt19937& rng, int n, int m, int r) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  QpProblem qp(n, m, r);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = u(rng);
  qp.W = a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    x0[i] = 0.5 * u(rng);
    qp.xi_lower[i] = x0[i] - (0.2 + u01(rng));
    qp.xi_upper[i] = x0[i] + (0.2 + u01(rng));
    qp.b[i] = 3.0 * u(rng);
  }
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j) qp.J(k, j) = u(rng);
  qp.d = qp.J * x0;
  for (int k = 0; k < r; ++k) {
    for (int j = 0; j < n; ++j) qp.A(k, j) = u(rng);
    const double ax = qp.A.row(k).dot(x0);
    const double kind = u01(rng);
    qp.a_lower[k] = ax - 0.05 - 0.3 * u01(rng);
    qp.a_upper[k] = ax + 0.05 + 0.3 * u01(rng);
    if (kind < 0.25) qp.a_lower[k] = -kInf;       // upper side only
    else if (kind < 0.5) qp.a_upper[k] = kInf;    // lower side only
  }
  return qp;
}

Settings Exact() {
  Settings s;
  s.time_cap_us = 0.0;  // exactness, not timing
  return s;
}

Settings Projection() {
  Settings s = Exact();
  s.method = Method::kProjection;
  s.max_iterations = 200000;
  s.tolerance = 1e-10;
  return s;
}

// Stationarity and sign conditions of the returned multipliers, checked independently:
// W x + b - J'y - A'lambda = nu with nu >= 0 at a lower bound, <= 0 at an upper one, 0 free;
// lambda_k >= 0 only if the lower side is active, <= 0 only if the upper one is.
void ExpectKktSigns(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y,
                    const Eigen::VectorXd& lambda, double tol, const std::string& what) {
  const Eigen::VectorXd nu = qp.W * x + qp.b - qp.J.transpose() * y - qp.A.transpose() * lambda;
  for (int i = 0; i < qp.n(); ++i) {
    const bool lo = std::abs(x[i] - qp.xi_lower[i]) <= tol, hi = std::abs(x[i] - qp.xi_upper[i]) <= tol;
    if (!lo) {
      EXPECT_LE(nu[i], tol) << what << " box " << i;
    }
    if (!hi) {
      EXPECT_GE(nu[i], -tol) << what << " box " << i;
    }
  }
  for (int k = 0; k < qp.r(); ++k) {
    const double ax = qp.A.row(k).dot(x);
    const bool lo = std::abs(ax - qp.a_lower[k]) <= tol, hi = std::abs(ax - qp.a_upper[k]) <= tol;
    if (!lo) {
      EXPECT_LE(lambda[k], tol) << what << " row " << k;
    }
    if (!hi) {
      EXPECT_GE(lambda[k], -tol) << what << " row " << k;
    }
  }
}

// A QP moving with t (b and the finite row limits), the controller's warm-started use.
QpProblem MovingRowQp(const QpProblem& base, int t) {
  QpProblem qp = base;
  const double s = 0.05 * t;
  for (int i = 0; i < base.n(); ++i) qp.b[i] += 2.0 * std::sin(s + i);
  for (int k = 0; k < base.r(); ++k) {
    if (std::isfinite(qp.a_lower[k])) qp.a_lower[k] += 0.1 * std::sin(2.0 * s + k);
    if (std::isfinite(qp.a_upper[k])) qp.a_upper[k] += 0.1 * std::sin(2.0 * s + k);
  }
  return qp;
}

TEST(InequalityRowsTest, DiscreteMatchesEnumeratedReference) {
  std::mt19937 rng(101);
  int active_rows = 0, inactive_rows = 0, one_sided_active = 0, cases = 0;
  for (int t = 0; t < 60; ++t) {
    const int n = 3 + t % 3, m = t % 3 == 0 ? 0 : 1 + t % 2, r = 1 + t % 3;
    const QpProblem qp = RandomRowQp(rng, n, m, r);
    const testing::Enumerated ref = EnumerateMinimum(qp);
    if (!ref.any_feasible) continue;
    ++cases;
    LviSolver dut(n, m, r, Exact());
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << "case " << t;
    EXPECT_LE((dut.x() - ref.x).cwiseAbs().maxCoeff(), 1e-7) << "case " << t;
    EXPECT_LE(info.row_violation, 1e-9);
    ExpectKktSigns(qp, dut.x(), dut.y(), dut.lambda(), 1e-7, "case " + std::to_string(t));
    for (int k = 0; k < r; ++k) {
      const double ax = qp.A.row(k).dot(ref.x);
      const bool act = std::abs(ax - qp.a_lower[k]) < 1e-9 || std::abs(ax - qp.a_upper[k]) < 1e-9;
      active_rows += act;
      inactive_rows += !act;
      one_sided_active += act && (std::isinf(qp.a_lower[k]) || std::isinf(qp.a_upper[k]));
    }
  }
  EXPECT_GE(cases, 40);
  // The cases exercised both kinds of rows, and one-sided rows at their bound.
  EXPECT_GE(active_rows, 10);
  EXPECT_GE(inactive_rows, 10);
  EXPECT_GE(one_sided_active, 3);
}

// Warm-started along a moving QP (the controller's use): from the second tick on, the
// solver first tries the previous tick's active rows as equalities (lvi_solver.h, fast path);
// every tick must still be the reference's minimiser, with active rows changing on the way.
TEST(InequalityRowsTest, WarmSequenceMatchesEnumeratedReference) {
  std::mt19937 rng(707);
  const QpProblem base = RandomRowQp(rng, 5, 2, 3);
  LviSolver dut(5, 2, 3, Exact());
  int changes = 0, prev_active = -1, ticks = 0;
  for (int t = 0; t < 80; ++t) {
    const QpProblem qp = MovingRowQp(base, t);
    const testing::Enumerated ref = EnumerateMinimum(qp);
    if (!ref.any_feasible) continue;
    ++ticks;
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << "tick " << t;
    EXPECT_LE((dut.x() - ref.x).cwiseAbs().maxCoeff(), 1e-7) << "tick " << t;
    ExpectKktSigns(qp, dut.x(), dut.y(), dut.lambda(), 1e-7, "tick " + std::to_string(t));
    int pattern = 0;
    for (int k = 0; k < 3; ++k) pattern = 3 * pattern + (dut.lambda()[k] > 0 ? 1 : (dut.lambda()[k] < 0 ? 2 : 0));
    changes += prev_active >= 0 && pattern != prev_active;
    prev_active = pattern;
  }
  EXPECT_GE(ticks, 60);
  EXPECT_GE(changes, 2);  // the active rows changed along the sequence
}

// The warm moving sequence of WarmSequenceMatchesEnumeratedReference, for the controller's
// solver (ActiveSetSolver: the rows' fast path certifies its answer itself, and that
// certificate is reused, not recomputed): every feasible tick's reported certificate must be
// the certificate of the answer it returned, computed afresh here. (That the answers are the
// minimisers is that test's, on the same sequence; not enumerated again here, to stay fast.)
TEST(InequalityRowsTest, ActiveSetSolverReportsTheCertificateOfItsAnswer) {
  std::mt19937 rng(707);
  const QpProblem base = RandomRowQp(rng, 5, 2, 3);
  const Settings st = Exact();
  ActiveSetSolver dut(5, 2, 3, st);
  int ticks = 0, changes = 0, prev = -1;
  for (int t = 0; t < 80; ++t) {
    const QpProblem qp = MovingRowQp(base, t);
    const Info& info = dut.Solve(qp);
    if (info.status == Status::kInfeasible) continue;
    ++ticks;
    const Certificate c = Certify(qp, dut.x(), dut.y(), dut.lambda(), st.tolerance, st.tolerance_rel);
    ASSERT_TRUE(c.ok) << "tick " << t;
    EXPECT_EQ(info.status, Status::kSolved) << "tick " << t;
    EXPECT_EQ(info.certified, c.ok) << "tick " << t;
    EXPECT_EQ(info.primal_residual, c.primal) << "tick " << t;
    EXPECT_EQ(info.dual_residual, c.dual) << "tick " << t;
    EXPECT_EQ(info.relative_residual, c.relative) << "tick " << t;
    EXPECT_EQ(info.active_rows, c.active_rows) << "tick " << t;
    double rv = 0.0;
    for (int k = 0; k < qp.r(); ++k) {
      const double ax = qp.A.row(k).dot(dut.x());
      rv = std::max({rv, qp.a_lower[k] - ax, ax - qp.a_upper[k]});
    }
    EXPECT_NEAR(info.row_violation, rv, 1e-15) << "tick " << t;
    int pattern = 0;
    for (int k = 0; k < 3; ++k) pattern = 3 * pattern + (dut.lambda()[k] > 0 ? 1 : (dut.lambda()[k] < 0 ? 2 : 0));
    changes += prev >= 0 && pattern != prev;
    prev = pattern;
  }
  EXPECT_GE(ticks, 60);
  EXPECT_GE(changes, 2);  // both the fast path and the lifted solve (on a change) were used
}

// LviSolver::SolveAdmitted (no input check, no clock; ActiveSetSolver's entry) gives the
// checked entry's answer bit for bit, with and without rows, and reports solve_us = 0.
TEST(InequalityRowsTest, SolveAdmittedMatchesSolveBitForBit) {
  std::mt19937 rng(909);
  for (const int r : {0, 3}) {
    const QpProblem base = RandomRowQp(rng, 5, 2, r);
    LviSolver checked(5, 2, r, Exact()), admitted(5, 2, r, Exact());
    for (int t = 0; t < 60; ++t) {
      const QpProblem qp = MovingRowQp(base, t);
      const Info a = checked.Solve(qp);
      const Info b = admitted.SolveAdmitted(qp);
      ASSERT_EQ(a.status, b.status) << "r " << r << " tick " << t;
      EXPECT_EQ(b.solve_us, 0.0);
      EXPECT_GT(a.solve_us, 0.0);
      EXPECT_EQ(a.iterations, b.iterations);
      for (int i = 0; i < 5; ++i) EXPECT_EQ(checked.x()[i], admitted.x()[i]) << "r " << r << " tick " << t;
      for (int k = 0; k < 2; ++k) EXPECT_EQ(checked.y()[k], admitted.y()[k]);
      for (int k = 0; k < r; ++k) EXPECT_EQ(checked.lambda()[k], admitted.lambda()[k]);
    }
  }
}

// Settings::measure_solve_time = false: Info::solve_us is exactly 0 (nothing measured) and
// the answers are those of the measured solver bit for bit, in ActiveSetSolver and in
// LviSolver::Solve, with and without rows, invalid input included; measured, solve_us > 0.
TEST(InequalityRowsTest, UnmeasuredSolveTimeIsZeroAndChangesNoBit) {
  std::mt19937 rng(911);
  Settings unmeasured = Exact();
  unmeasured.measure_solve_time = false;
  for (const int r : {0, 3}) {
    const QpProblem base = RandomRowQp(rng, 5, 2, r);
    ActiveSetSolver as_on(5, 2, r, Exact()), as_off(5, 2, r, unmeasured);
    LviSolver lvi_on(5, 2, r, Exact()), lvi_off(5, 2, r, unmeasured);
    for (int t = 0; t < 41; ++t) {
      QpProblem qp = MovingRowQp(base, t);
      if (t == 40) qp.b[1] = std::numeric_limits<double>::quiet_NaN();  // invalid input too
      const std::string at = "r " + std::to_string(r) + " tick " + std::to_string(t);
      const Info a = as_on.Solve(qp), b = as_off.Solve(qp);
      const Info c = lvi_on.Solve(qp), d = lvi_off.Solve(qp);
      EXPECT_EQ(t == 40, b.status == Status::kInvalidInput) << at;
      EXPECT_EQ(b.solve_us, 0.0) << at;
      EXPECT_EQ(d.solve_us, 0.0) << at;
      EXPECT_GT(a.solve_us, 0.0) << at;
      EXPECT_GT(c.solve_us, 0.0) << at;
      EXPECT_EQ(a.status, b.status) << at;
      EXPECT_EQ(c.status, d.status) << at;
      EXPECT_EQ(a.iterations, b.iterations) << at;
      EXPECT_EQ(c.iterations, d.iterations) << at;
      EXPECT_EQ(a.kkt_residual, b.kkt_residual) << at;
      for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(as_on.x()[i], as_off.x()[i]) << at;
        EXPECT_EQ(lvi_on.x()[i], lvi_off.x()[i]) << at;
      }
      for (int k = 0; k < 2; ++k) EXPECT_EQ(as_on.y()[k], as_off.y()[k]) << at;
      for (int k = 0; k < r; ++k) EXPECT_EQ(as_on.lambda()[k], as_off.lambda()[k]) << at;
    }
  }
}

// One type, two roles (qp_problem.h): a QP's absent row limits are -+inf, its time
// derivative's are 0 (a fixed limit does not move); everything else starts at zero in both.
TEST(InequalityRowsTest, QpDataRolesDifferOnlyInTheRowLimits) {
  const QpData qp(4, 2, 3), dqp = QpData::Derivative(4, 2, 3);
  for (const QpData* q : {&qp, &dqp}) {
    EXPECT_EQ(q->n(), 4);
    EXPECT_EQ(q->m(), 2);
    EXPECT_EQ(q->r(), 3);
    EXPECT_EQ(q->W.norm() + q->b.norm() + q->J.norm() + q->d.norm() + q->A.norm(), 0.0);
    EXPECT_EQ(q->xi_lower.norm() + q->xi_upper.norm(), 0.0);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(qp.a_lower[k], -kInf);
    EXPECT_EQ(qp.a_upper[k], kInf);
    EXPECT_EQ(dqp.a_lower[k], 0.0);
    EXPECT_EQ(dqp.a_upper[k], 0.0);
  }
  QpData re = qp;
  re.ResizeDerivative(2, 1, 1);
  EXPECT_EQ(re.a_lower[0], 0.0);
  EXPECT_EQ(re.a_upper[0], 0.0);
  EXPECT_EQ(re.n(), 2);
}

TEST(InequalityRowsTest, ProjectionMatchesEnumeratedReference) {
  std::mt19937 rng(202);
  int cases = 0;
  for (int t = 0; t < 25; ++t) {
    const int n = 3 + t % 2, m = t % 2, r = 1 + t % 3;
    const QpProblem qp = RandomRowQp(rng, n, m, r);
    const testing::Enumerated ref = EnumerateMinimum(qp);
    if (!ref.any_feasible) continue;
    ++cases;
    QpSolver dut(n, m, r, Projection());
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << "case " << t;
    // Residual (29) <= 1e-10 bounds |x - x*| by ~cond * 1e-10; 1e-6 leaves room for cond ~1e4.
    EXPECT_LE((dut.x() - ref.x).cwiseAbs().maxCoeff(), 1e-6) << "case " << t;
    ExpectKktSigns(qp, dut.x(), dut.y(), dut.lambda(), 1e-6, "case " + std::to_string(t));
  }
  EXPECT_GE(cases, 15);
}

// A row that no point of the box meets: infeasible by the reference; the discrete method says
// kInfeasible (x finite, inside the box); an inverted row (a- > a+) too, in both methods.
TEST(InequalityRowsTest, InfeasibleRowsAreReportedInfeasible) {
  std::mt19937 rng(303);
  QpProblem qp = RandomRowQp(rng, 4, 1, 2);
  qp.A.row(1) = Eigen::RowVectorXd::Unit(4, 0);
  qp.a_lower[1] = qp.xi_upper[0] + 0.5;  // x0 >= beyond its upper bound
  qp.a_upper[1] = kInf;
  ASSERT_FALSE(EnumerateMinimum(qp).any_feasible);
  LviSolver dut(4, 1, 2, Exact());
  const Info& info = dut.Solve(qp);
  EXPECT_EQ(info.status, Status::kInfeasible);
  EXPECT_STREQ(ToString(info.status), "infeasible");
  EXPECT_TRUE(dut.x().allFinite());
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(dut.x()[i], qp.xi_lower[i]);
    EXPECT_LE(dut.x()[i], qp.xi_upper[i]);
  }
  EXPECT_GT(info.row_violation, 0.4);  // reported: how far the row is from being met

  QpProblem inverted = RandomRowQp(rng, 4, 1, 2);
  inverted.a_lower[0] = 1.0;
  inverted.a_upper[0] = 0.5;
  EXPECT_EQ(LviSolver(4, 1, 2, Exact()).Solve(inverted).status, Status::kInfeasible);
  // The library's classes: an inverted row is bad input (the library's contract), unless the
  // caller asks for the controller's midpoint rule (inverted_limits_invalid = false).
  EXPECT_EQ(QpSolver(4, 1, 2, Projection()).Solve(inverted).status, Status::kInvalidInput);
  EXPECT_EQ(QpSolver(4, 1, 2, Exact()).Solve(inverted).status, Status::kInvalidInput);
  Settings midpoint = Projection();
  midpoint.inverted_limits_invalid = false;
  EXPECT_EQ(QpSolver(4, 1, 2, midpoint).Solve(inverted).status, Status::kInfeasible);
}

// Degenerate rows: a row repeated (both copies active: their multipliers are not unique, x is),
// a zero row that holds (0 in [a-, a+]) and one that cannot (0 outside).
TEST(InequalityRowsTest, DegenerateRowsDuplicateAndZero) {
  std::mt19937 rng(404);
  int active_duplicates = 0;
  for (int t = 0; t < 12; ++t) {
    QpProblem qp = RandomRowQp(rng, 4, 1, 3);
    qp.A.row(1) = qp.A.row(0);
    qp.a_lower[1] = qp.a_lower[0];
    qp.a_upper[1] = qp.a_upper[0];
    qp.A.row(2).setZero();
    qp.a_lower[2] = -0.1;
    qp.a_upper[2] = t % 2 == 0 ? 0.2 : kInf;
    const testing::Enumerated ref = EnumerateMinimum(qp);
    if (!ref.any_feasible) continue;
    const double ax = qp.A.row(0).dot(ref.x);
    active_duplicates += std::abs(ax - qp.a_lower[0]) < 1e-9 || std::abs(ax - qp.a_upper[0]) < 1e-9;
    LviSolver dut(4, 1, 3, Exact());
    ASSERT_EQ(dut.Solve(qp).status, Status::kSolved) << t;
    EXPECT_LE((dut.x() - ref.x).cwiseAbs().maxCoeff(), 1e-7) << t;
    QpSolver pc(4, 1, 3, Projection());
    ASSERT_EQ(pc.Solve(qp).status, Status::kSolved) << t;
    EXPECT_LE((pc.x() - ref.x).cwiseAbs().maxCoeff(), 1e-6) << t;
    // The duplicated constraint's total multiplier is unique.
    EXPECT_NEAR(dut.lambda()[0] + dut.lambda()[1], pc.lambda()[0] + pc.lambda()[1], 1e-5) << t;
  }
  EXPECT_GE(active_duplicates, 3);
  QpProblem qp = RandomRowQp(rng, 4, 1, 1);
  qp.A.row(0).setZero();
  qp.a_lower[0] = 0.1;  // 0 >= 0.1: never
  ASSERT_FALSE(EnumerateMinimum(qp).any_feasible);
  EXPECT_EQ(LviSolver(4, 1, 1, Exact()).Solve(qp).status, Status::kInfeasible);
}

TEST(InequalityRowsTest, BadRowInputIsInvalidAndNetworkRejectsRows) {
  std::mt19937 rng(505);
  QpProblem qp = RandomRowQp(rng, 4, 1, 2);
  QpProblem nan = qp;
  nan.A(1, 2) = std::numeric_limits<double>::quiet_NaN();
  QpProblem wrong = qp;
  wrong.A.resize(1, 4);
  wrong.a_lower.resize(1);
  wrong.a_upper.resize(1);
  QpProblem plus_inf_lower = qp;
  plus_inf_lower.a_lower[0] = kInf;
  LviSolver dut(4, 1, 2, Exact());
  EXPECT_EQ(dut.Solve(nan).status, Status::kInvalidInput);
  EXPECT_EQ(dut.Solve(wrong).status, Status::kInvalidInput);
  EXPECT_EQ(dut.Solve(plus_inf_lower).status, Status::kInvalidInput);
  EXPECT_EQ(dut.info().iterations, 0);
  EXPECT_TRUE(dut.x().isZero());
  // A solver sized without rows does not silently drop them.
  EXPECT_EQ(LviSolver(4, 1, Exact()).Solve(qp).status, Status::kInvalidInput);
  EXPECT_EQ(QpSolver(4, 1, 2, Projection()).Solve(nan).status, Status::kInvalidInput);
  Settings net = Exact();
  net.method = Method::kNetwork;
  try {
    QpSolver bad(4, 1, 2, net);
    FAIL() << "network with rows constructed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("network does not take inequality rows"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(QpSolver(4, 1, 0, net));
}

// Rows moving in time: xdot from the differentiated lifted KKT system equals the central
// difference of the solution along the motion (active set fixed over the step).
TEST(InequalityRowsTest, XdotWithRowsMatchesFiniteDifference) {
  std::mt19937 rng(606);
  int checked = 0;
  for (int t = 0; t < 20 && checked < 6; ++t) {
    const QpProblem q0 = RandomRowQp(rng, 5, 1, 2);
    QpData dq = QpData::Derivative(5, 1, 2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 5; ++i) dq.b[i] = u(rng);
    dq.d[0] = u(rng);
    for (int k = 0; k < 2; ++k) {
      for (int j = 0; j < 5; ++j) dq.A(k, j) = 0.3 * u(rng);
      dq.a_lower[k] = std::isinf(q0.a_lower[k]) ? 0.0 : 0.2 * u(rng);
      dq.a_upper[k] = std::isinf(q0.a_upper[k]) ? 0.0 : 0.2 * u(rng);
    }
    auto at = [&](double h) {
      QpProblem q = q0;
      q.b += h * dq.b;
      q.d += h * dq.d;
      q.A += h * dq.A;
      for (int k = 0; k < 2; ++k) {
        if (std::isfinite(q.a_lower[k])) q.a_lower[k] += h * dq.a_lower[k];
        if (std::isfinite(q.a_upper[k])) q.a_upper[k] += h * dq.a_upper[k];
      }
      return q;
    };
    LviSolver dut(5, 1, 2, Exact()), plus(5, 1, 2, Exact()), minus(5, 1, 2, Exact());
    if (dut.Solve(q0, dq).status != Status::kSolved) continue;
    if (dut.info().active_rows == 0) continue;  // only cases with an active row
    const double h = 1e-6;
    plus.Solve(at(h));
    minus.Solve(at(-h));
    const Eigen::VectorXd fd = (plus.x() - minus.x()) / (2 * h);
    // Same active set on both sides (else the derivative is one-sided): skip those.
    if ((plus.lambda().array() != 0.0).matrix() != (minus.lambda().array() != 0.0).matrix()) continue;
    EXPECT_LE((dut.xdot() - fd).cwiseAbs().maxCoeff(), 1e-5 * (1.0 + fd.cwiseAbs().maxCoeff()))
        << "case " << t;
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

// The certificate's row terms against their definitions, computed here with Eigen's products
// (another summation order: agreement to round-off, 1e-12 relative): Certificate::row_violation
// = max_k max(a-_k - A_k x, A_k x - a+_k, 0) (and RowViolation's value bit for bit), and the
// stationarity nu = W x + b - J'y - A'lambda over every row, whichever multipliers are zero
// (Certify sums only the nonzero ones' terms: with all rows, the dual residual, its scale and
// the relative residual must come out the same). Points off the optimum (rows violated and
// slack), multipliers with zeros (+0 and -0) among both signs.
TEST(InequalityRowsTest, CertificateRowTermsMatchTheirDefinitions) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  int violated = 0, mixed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 5, m = trial % 3, r = 1 + trial % 10;
    const QpProblem qp = RandomRowQp(rng, n, m, r);
    Eigen::VectorXd x(n), y(m), lambda(r);
    for (int i = 0; i < n; ++i) x[i] = u(rng);
    for (int k = 0; k < m; ++k) y[k] = 2.0 * u(rng);
    int zeros = 0;
    for (int k = 0; k < r; ++k) {
      const double p = u01(rng);
      lambda[k] = p < 0.3 ? 0.0 : (p < 0.5 ? -0.0 : 3.0 * u(rng));
      zeros += lambda[k] == 0.0;
    }
    mixed += zeros > 0 && zeros < r;
    const Certificate c = Certify(qp, x, y, lambda, 1e-9, 1e-9);
    double rv = 0.0;
    const Eigen::VectorXd ax = qp.A * x;
    for (int k = 0; k < r; ++k) rv = std::max({rv, qp.a_lower[k] - ax[k], ax[k] - qp.a_upper[k]});
    violated += rv > 0.0;
    EXPECT_NEAR(c.row_violation, rv, 1e-12 * (1.0 + ax.cwiseAbs().maxCoeff()))
        << "trial " << trial;
    EXPECT_EQ(c.row_violation, RowViolation(qp, x)) << "trial " << trial;
    // The dual side from the definitions (certificate.h): nu's sign test at each box bound.
    const Eigen::VectorXd wx = qp.W * x, jty = qp.J.transpose() * y;
    const Eigen::VectorXd aty = qp.A.transpose() * lambda;
    const Eigen::VectorXd nu = wx + qp.b - jty - aty;
    double dscale = lambda.cwiseAbs().maxCoeff();
    for (int i = 0; i < n; ++i)
      dscale = std::max({dscale, std::abs(wx[i]), std::abs(qp.b[i]), std::abs(jty[i]),
                         std::abs(aty[i])});
    // A multiplier's sign violation for a value v in [lo, hi] (at a side within the primal tol).
    auto violation = [&c](double mult, double v, double lo, double hi) {
      const bool at_lo = v - lo <= c.primal_tol, at_hi = hi - v <= c.primal_tol;
      if (at_lo && at_hi) return 0.0;
      if (at_lo) return std::max(0.0, -mult);
      return at_hi ? std::max(0.0, mult) : std::abs(mult);
    };
    double dual = 0.0;
    for (int i = 0; i < n; ++i)
      dual = std::max(dual, violation(nu[i], x[i], qp.xi_lower[i], qp.xi_upper[i]));
    for (int k = 0; k < r; ++k)
      dual = std::max(dual, violation(lambda[k], ax[k], qp.a_lower[k], qp.a_upper[k]));
    EXPECT_NEAR(c.dual_scale, dscale, 1e-12 * (1.0 + dscale)) << "trial " << trial;
    EXPECT_NEAR(c.dual, dual, 1e-12 * (1.0 + dscale)) << "trial " << trial;
  }
  EXPECT_GE(violated, 50);  // both kinds of point were drawn
  EXPECT_GE(mixed, 100);
}

// The rows' fast path's square case (lvi_solver.cc SquareRows: m equality rows plus the active
// rows as many as the variables, every bound free): rows with a- = a+ are active at every
// feasible point, one more row is one-sided and far, the box is wide; so from the second tick on
// (the first has no previous active rows) every tick is that case, x is the solution of
// [J; A_eq] x = [d; a_eq] (Eigen's FullPivLU here) and (x, y, lambda) must pass the
// long-double KKT judge (qp_judge.h). Shapes: (n, m, rows with a- = a+) = (3, 2, 1), (5, 3, 2),
// (7, 6, 1) (the Panda bench's).
TEST(InequalityRowsTest, SquareFastPathAnswersAreKktPoints) {
  std::mt19937 rng(5151);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& [n, m, eq] : {std::tuple{3, 2, 1}, std::tuple{5, 3, 2}, std::tuple{7, 6, 1}}) {
    const int r = eq + 1;
    QpProblem base = RandomRowQp(rng, n, m, r);
    base.xi_lower.setConstant(-100.0);
    base.xi_upper.setConstant(100.0);
    for (int k = 0; k < eq; ++k) base.a_lower[k] = base.a_upper[k] = 0.1 * (k + 1);
    base.a_lower[eq] = -kInf;
    base.a_upper[eq] = 1e3;
    LviSolver dut(n, m, r, Exact());
    const int ticks = 40;
    for (int t = 0; t < ticks; ++t) {
      QpProblem qp = base;
      for (int i = 0; i < n; ++i) qp.b[i] += 2.0 * std::sin(0.1 * t + i);
      for (int k = 0; k < eq; ++k)
        qp.a_lower[k] = qp.a_upper[k] = base.a_lower[k] + 0.05 * std::sin(0.2 * t + k);
      const Info& info = dut.Solve(qp);
      ASSERT_EQ(info.status, Status::kSolved) << "n " << n << " tick " << t;
      Eigen::MatrixXd ja(n, n);
      Eigen::VectorXd da(n);
      ja << qp.J, qp.A.topRows(eq);
      da << qp.d, qp.a_lower.head(eq);
      const Eigen::VectorXd want = ja.fullPivLu().solve(da);
      EXPECT_LE((dut.x() - want).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + want.cwiseAbs().maxCoeff()))
          << "n " << n << " tick " << t;
      EXPECT_TRUE(testing::Judge(qp, dut.x(), dut.y(), dut.lambda(), 1e-9L).optimal)
          << "n " << n << " tick " << t;
      EXPECT_EQ(dut.lambda()[eq], 0.0) << "n " << n << " tick " << t;  // the far row inactive
    }
    EXPECT_EQ(dut.square_solves(), ticks - 1) << "n " << n;
  }
}

}  // namespace
}  // namespace lvi::qp
