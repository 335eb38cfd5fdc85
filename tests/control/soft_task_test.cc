// qp::SoftTaskSolver against references computed here, independently of the LVI solver:
//   * the best task approximation r* = J x* of min 1/2 |J x - d|^2 over the box, by a long
//     projected-gradient run (its image J x* is unique even where x* is not);
//   * the scheme's optimum among the box points with J x = r*, by enumerating every active set
//     (each variable at its lower bound, its upper bound or free: 3^n faces), solving the
//     equality-constrained problem on each face with a rank-revealing decomposition and keeping
//     the best point that lies in the box.
// Small n (4) and m (2), with a zero column and two parallel columns in J so that stage 2 has
// freedom left to decide. Fixed seeds.
#include "qp/soft_task.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace lvi::qp {
namespace {

constexpr int kN = 4;
constexpr int kM = 2;

struct Problem {
  QpProblem qp{kN, kM};
};

Problem RandomInfeasible(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  QpProblem& qp = p.qp;
  Eigen::MatrixXd a(kN, kN);
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) a(i, j) = u(rng);
  qp.W = a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(kN, kN);
  for (int i = 0; i < kN; ++i) qp.b[i] = u(rng);
  for (int k = 0; k < kM; ++k) {
    qp.J(k, 0) = u(rng);
    qp.J(k, 1) = 2.0 * qp.J(k, 0);  // parallel to column 0: a direction J cannot see
    qp.J(k, 2) = u(rng);
    qp.J(k, 3) = 0.0;               // like a wrist joint at the wrist centre
  }
  for (int i = 0; i < kN; ++i) {
    const double c = 0.3 * u(rng), w = 0.2 + 0.5 * std::fabs(u(rng));
    qp.xi_lower[i] = c - w;
    qp.xi_upper[i] = c + w;
  }
  // d far outside J(box): |J x| <= sum of |column| * max|x| < 10.
  for (int k = 0; k < kM; ++k) qp.d[k] = 10.0 * u(rng) + (u(rng) > 0 ? 15.0 : -15.0);
  return p;
}

// min 1/2 |J x - d|^2 over the box by projected gradient with step 1/L; returns x (J x -> r*).
Eigen::VectorXd ProjectedGradientLeastSquares(const QpProblem& qp, int iterations) {
  const Eigen::MatrixXd jtj = qp.J.transpose() * qp.J;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(jtj, Eigen::EigenvaluesOnly);
  const double lip = es.eigenvalues()[kN - 1];  // ascending
  Eigen::VectorXd x = 0.5 * (qp.xi_lower + qp.xi_upper);
  for (int it = 0; it < iterations; ++it) {
    const Eigen::VectorXd g = qp.J.transpose() * (qp.J * x - qp.d);
    x = (x - g / lip).cwiseMax(qp.xi_lower).cwiseMin(qp.xi_upper);
  }
  return x;
}

double Objective(const QpProblem& qp, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(qp.W * x) + qp.b.dot(x);
}

// min 1/2 x'Wx + b'x  s.t.  J x = r, box, by enumeration of the 3^n faces.
Eigen::VectorXd EnumerateEqualityQp(const QpProblem& qp, const Eigen::VectorXd& r) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x = Eigen::VectorXd::Constant(kN, NAN);
  int faces = 1;
  for (int i = 0; i < kN; ++i) faces *= 3;
  for (int code = 0; code < faces; ++code) {
    int c = code, nf = 0;
    int state[kN];
    for (int i = 0; i < kN; ++i) {
      state[i] = c % 3 - 1;  // -1 lower, 0 free, +1 upper
      c /= 3;
      nf += state[i] == 0;
    }
    Eigen::VectorXd x = Eigen::VectorXd::Zero(kN);
    for (int i = 0; i < kN; ++i)
      if (state[i] != 0) x[i] = state[i] < 0 ? qp.xi_lower[i] : qp.xi_upper[i];
    if (nf > 0) {
      // KKT on the free variables: [W_FF J_F'; J_F 0] [x_F; -y] = [-(b_F + W_FA x_A); r - J_A x_A]
      Eigen::MatrixXd k = Eigen::MatrixXd::Zero(nf + kM, nf + kM);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nf + kM);
      int a = 0;
      for (int i = 0; i < kN; ++i) {
        if (state[i] != 0) continue;
        int b2 = 0;
        for (int j = 0; j < kN; ++j) {
          if (state[j] == 0) k(a, b2++) = qp.W(i, j);
          else rhs[a] -= qp.W(i, j) * x[j];
        }
        rhs[a] -= qp.b[i];
        for (int l = 0; l < kM; ++l) k(a, nf + l) = qp.J(l, i), k(nf + l, a) = qp.J(l, i);
        ++a;
      }
      for (int l = 0; l < kM; ++l) {
        rhs[nf + l] = r[l];
        for (int j = 0; j < kN; ++j)
          if (state[j] != 0) rhs[nf + l] -= qp.J(l, j) * x[j];
      }
      const Eigen::VectorXd sol = k.completeOrthogonalDecomposition().solve(rhs);
      a = 0;
      for (int i = 0; i < kN; ++i)
        if (state[i] == 0) x[i] = sol[a++];
    }
    if ((qp.J * x - r).norm() > 1e-8) continue;  // this face cannot meet J x = r
    bool inside = true;
    for (int i = 0; i < kN; ++i) inside &= x[i] >= qp.xi_lower[i] - 1e-10 && x[i] <= qp.xi_upper[i] + 1e-10;
    if (!inside) continue;
    const double f = Objective(qp, x);
    if (f < best) {
      best = f;
      best_x = x;
    }
  }
  return best_x;
}

TEST(SoftTask, InfeasibleTaskMatchesTheLexicographicReference) {
  std::mt19937 rng(12);
  SoftTaskSettings soft;
  soft.epsilon = 1e-9;  // close to the lexicographic limit; the default is checked below
  // The solver's full budget for stage 2: with the default cap (200) 2 of 200 such problems
  // fall back to x1, whose null-space part eps = 1e-9 cannot pin down (measured 6e-2 off).
  soft.stage2_max_iterations = 0;
  SoftTaskSolver dut(kN, kM, Settings(), soft);
  for (int trial = 0; trial < 25; ++trial) {
    const Problem p = RandomInfeasible(rng);
    const QpProblem& qp = p.qp;
    const SoftTaskInfo& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kInfeasible) << trial;  // d is out of J(box) by construction
    ASSERT_TRUE(info.relaxed) << trial;
    ASSERT_TRUE(info.usable) << trial;
    EXPECT_STREQ(info.status_name, "task_relaxed");
    const Eigen::VectorXd& x = dut.x();
    // Hard box, exactly.
    for (int i = 0; i < kN; ++i) {
      EXPECT_GE(x[i], qp.xi_lower[i]) << trial;
      EXPECT_LE(x[i], qp.xi_upper[i]) << trial;
    }
    const Eigen::VectorXd xpg = ProjectedGradientLeastSquares(qp, 200000);
    const Eigen::VectorXd rstar = qp.J * xpg;
    // Task: as close as the box allows (the reference's residual, up to its own convergence).
    EXPECT_LE((qp.J * x - qp.d).norm(), (rstar - qp.d).norm() + 1e-7) << trial;
    EXPECT_NEAR(info.task_residual, (qp.J * x - qp.d).norm(), 1e-12) << trial;
    EXPECT_LT((qp.J * x - rstar).norm(), 1e-6) << trial;
    // Scheme: the best objective among the box points meeting J x = r*.
    const Eigen::VectorXd xref = EnumerateEqualityQp(qp, rstar);
    ASSERT_TRUE(xref.allFinite()) << trial;
    EXPECT_LT((x - xref).norm(), 1e-5) << trial << " stage1 " << ToString(info.stage1_status) << " stage2 " << ToString(info.stage2_status) << " it " << info.iterations << "\nx    " << x.transpose() << "\nxref " << xref.transpose();
    EXPECT_LE(Objective(qp, x), Objective(qp, xref) + 1e-6) << trial;
  }
}

// min 1/2 x'Qx + c'x over the box by enumeration of the 3^n faces (Q positive definite): the
// face optimum that lies in the box and has the least objective.
Eigen::VectorXd EnumerateBoxQp(const Eigen::MatrixXd& Q, const Eigen::VectorXd& c, const QpProblem& box) {
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_x = Eigen::VectorXd::Constant(kN, NAN);
  int faces = 1;
  for (int i = 0; i < kN; ++i) faces *= 3;
  for (int code = 0; code < faces; ++code) {
    int cc = code;
    int state[kN];
    std::vector<int> fr;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(kN);
    for (int i = 0; i < kN; ++i) {
      state[i] = cc % 3 - 1;
      cc /= 3;
      if (state[i] == 0) fr.push_back(i);
      else x[i] = state[i] < 0 ? box.xi_lower[i] : box.xi_upper[i];
    }
    const int nf = static_cast<int>(fr.size());
    if (nf > 0) {
      Eigen::MatrixXd qf(nf, nf);
      Eigen::VectorXd rhs(nf);
      for (int a = 0; a < nf; ++a) {
        rhs[a] = -c[fr[a]];
        for (int j = 0; j < kN; ++j)
          if (state[j] != 0) rhs[a] -= Q(fr[a], j) * x[j];
        for (int b2 = 0; b2 < nf; ++b2) qf(a, b2) = Q(fr[a], fr[b2]);
      }
      const Eigen::VectorXd xf = qf.ldlt().solve(rhs);
      for (int a = 0; a < nf; ++a) x[fr[a]] = xf[a];
    }
    bool inside = true;
    for (int i = 0; i < kN; ++i) inside &= x[i] >= box.xi_lower[i] - 1e-12 && x[i] <= box.xi_upper[i] + 1e-12;
    if (!inside) continue;
    const double f = 0.5 * x.dot(Q * x) + c.dot(x);
    if (f < best) {
      best = f;
      best_x = x;
    }
  }
  return best_x;
}

// Damped settings (eps = 1e-2 everywhere: damping_max = epsilon) with a relaxation target x0:
// stage 1's minimiser of 1/2 |J x - d|^2 + eps s (1/2 (x - x0)'W(x - x0) + b'x) over the box,
// enumerated here from that definition, then the scheme's optimum with J x = J x1 (enumerated).
TEST(SoftTask, DefaultDampedLeastSquaresMatchesItsReference) {
  std::mt19937 rng(34);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SoftTaskSettings soft;
  soft.epsilon = soft.damping_max = 1e-2;
  SoftTaskSolver dut(kN, kM, Settings(), soft);
  const double eps = soft.epsilon;
  int stage2 = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Problem p = RandomInfeasible(rng);
    const QpProblem& qp = p.qp;
    Eigen::VectorXd x0(kN);
    for (int i = 0; i < kN; ++i) x0[i] = u(rng);
    dut.SetRelaxationTarget(x0);
    const SoftTaskInfo& info = dut.Solve(qp);
    ASSERT_TRUE(info.relaxed) << trial;
    const double w = eps * qp.J.squaredNorm() / qp.W.trace();
    const Eigen::MatrixXd q1 = qp.J.transpose() * qp.J + w * qp.W;
    const Eigen::VectorXd c1 = -qp.J.transpose() * qp.d + w * (qp.b - qp.W * x0);
    const Eigen::VectorXd x1 = EnumerateBoxQp(q1, c1, qp);
    ASSERT_TRUE(x1.allFinite()) << trial;
    const Eigen::VectorXd xref = EnumerateEqualityQp(qp, qp.J * x1);
    ASSERT_TRUE(xref.allFinite()) << trial;
    EXPECT_LT((dut.x() - (info.stage2_used ? xref : x1)).norm(), 1e-6) << trial;
    EXPECT_LT((qp.J * dut.x() - qp.J * x1).norm(), 1e-6) << trial;  // the task part is stage 1's
    stage2 += info.stage2_used;
  }
  std::printf("[ soft_task ] damped settings: stage 2 used in %d of 50\n", stage2);
}

TEST(SoftTask, FeasibleTaskIsTheSchemesOwnSolution) {
  std::mt19937 rng(56);
  SoftTaskSolver dut(kN, kM);
  LviSolver ref(kN, kM);
  for (int trial = 0; trial < 10; ++trial) {
    Problem p = RandomInfeasible(rng);
    // d = J x0 for an x0 strictly inside the box: feasible.
    const Eigen::VectorXd x0 = 0.5 * (p.qp.xi_lower + p.qp.xi_upper);
    p.qp.d = p.qp.J * x0;
    const SoftTaskInfo& info = dut.Solve(p.qp);
    const Info& rinfo = ref.Solve(p.qp);
    EXPECT_EQ(info.status, Status::kSolved);
    EXPECT_EQ(rinfo.status, Status::kSolved);
    EXPECT_FALSE(info.relaxed);
    EXPECT_STREQ(info.status_name, "solved");
    EXPECT_EQ(info.task_residual, 0.0);
    EXPECT_EQ((dut.x() - ref.x()).cwiseAbs().maxCoeff(), 0.0);  // the same solver, same input
  }
}

TEST(SoftTask, DisabledLeavesTheInfeasibleStatus) {
  std::mt19937 rng(78);
  SoftTaskSettings soft;
  soft.enabled = false;
  SoftTaskSolver dut(kN, kM, Settings(), soft);
  const SoftTaskInfo& info = dut.Solve(RandomInfeasible(rng).qp);
  EXPECT_EQ(info.status, Status::kInfeasible);
  EXPECT_FALSE(info.relaxed);
  EXPECT_FALSE(info.usable);
  EXPECT_STREQ(info.status_name, "infeasible");
}

TEST(SoftTask, InvertedBoxFixesThatJointAtTheMidpoint) {
  std::mt19937 rng(90);
  SoftTaskSolver dut(kN, kM);
  Problem p = RandomInfeasible(rng);
  p.qp.xi_lower[2] = 0.4;
  p.qp.xi_upper[2] = 0.2;  // inverted
  const SoftTaskInfo& info = dut.Solve(p.qp);
  EXPECT_TRUE(info.relaxed);
  EXPECT_EQ(info.inverted_bounds, 1);
  EXPECT_NEAR(dut.x()[2], 0.3, 1e-12);
  EXPECT_TRUE(dut.x().allFinite());
}

TEST(SoftTask, RelaxationBoundsTightenOnlyRelaxedTicksAndNeverInvert) {
  std::mt19937 rng(13);
  SoftTaskSolver dut(kN, kM);
  Problem p = RandomInfeasible(rng);
  const QpProblem& qp = p.qp;
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(kN, -INFINITY), hi = Eigen::VectorXd::Constant(kN, INFINITY);
  const double mid0 = 0.5 * (qp.xi_lower[0] + qp.xi_upper[0]);
  lo[0] = mid0;                      // inside the box: tightens joint 0 to [mid0, xi+]
  hi[1] = qp.xi_lower[1] - 1.0;      // below the box: clipped to xi-, joint 1 pinned there
  dut.SetRelaxationBounds(lo, hi);
  ASSERT_TRUE(dut.Solve(qp).relaxed);
  EXPECT_GE(dut.x()[0], mid0);
  EXPECT_EQ(dut.x()[1], qp.xi_lower[1]);
  for (int i = 0; i < kN; ++i) {
    EXPECT_GE(dut.x()[i], qp.xi_lower[i]);
    EXPECT_LE(dut.x()[i], qp.xi_upper[i]);
  }
  // A feasible problem ignores them: the scheme's own solution.
  p.qp.d = p.qp.J * (0.5 * (p.qp.xi_lower + p.qp.xi_upper));
  LviSolver ref(kN, kM);
  ref.Solve(p.qp);
  ASSERT_FALSE(dut.Solve(p.qp).relaxed);
  // Applied, the bounds would move x by O(1): joint 1 would be pinned at its lower bound.
  ASSERT_GT(ref.x()[1] - p.qp.xi_lower[1], 1e-3);
  // dut starts warm from the relaxed tick, ref cold: the same certified answer, to rounding (the
  // two take different paths through the active-set phases).
  EXPECT_LE((dut.x() - ref.x()).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + ref.x().cwiseAbs().maxCoeff()));
}

// The variable damping: eps = epsilon away from a singularity, damping_max at a rank-deficient J.
TEST(SoftTask, DampingGrowsTowardASingularity) {
  std::mt19937 rng(17);
  SoftTaskSolver dut(kN, kM);
  const SoftTaskSettings d;
  Problem p = RandomInfeasible(rng);
  p.qp.J << 1.0, 2.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0;  // sigma_min^2 / mean = 1 / 3: well conditioned
  p.qp.d << 40.0, 40.0;
  ASSERT_TRUE(dut.Solve(p.qp).relaxed);
  EXPECT_EQ(dut.info().epsilon, d.epsilon);
  p.qp.J.row(1) = p.qp.J.row(0);  // rank 1: at the singularity
  ASSERT_TRUE(dut.Solve(p.qp).relaxed);
  EXPECT_NEAR(dut.info().epsilon, d.damping_max, 1e-15);
  p.qp.J(1, 2) = 0.2;  // sigma_min small but not zero: in between
  ASSERT_TRUE(dut.Solve(p.qp).relaxed);
  EXPECT_GT(dut.info().epsilon, d.epsilon);
  EXPECT_LT(dut.info().epsilon, d.damping_max);
}

TEST(SoftTask, StageOneObjectiveIsLeastSquaresPlusTheScaledScheme) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Problem p = RandomInfeasible(rng);
  QpProblem qp1(kN, 0);
  const double eps = 1e-3;
  const double s = BuildTaskLeastSquares(p.qp, eps, qp1);
  EXPECT_NEAR(s, p.qp.J.squaredNorm() / p.qp.W.trace(), 1e-15);
  // The two objectives differ by the constant 1/2 |d|^2 at every x.
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd x(kN);
    for (int i = 0; i < kN; ++i) x[i] = u(rng);
    const double f1 = 0.5 * x.dot(qp1.W * x) + qp1.b.dot(x);
    const double want = 0.5 * (p.qp.J * x - p.qp.d).squaredNorm() + eps * s * Objective(p.qp, x) -
                        0.5 * p.qp.d.squaredNorm();
    EXPECT_NEAR(f1, want, 1e-12);
  }
}

// xdot of a relaxed solution against a central difference of the relaxed solution along a
// problem that moves linearly in time, qp(t) = qp + t dqp (away from active-set changes).
TEST(SoftTask, RelaxedSensitivityMatchesFiniteDifferences) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Problem p = RandomInfeasible(rng);
    QpData dqp = QpData::Derivative(kN, kM);
    Eigen::MatrixXd a(kN, kN);
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j) a(i, j) = 0.1 * u(rng);
    dqp.W = a + a.transpose();
    for (int i = 0; i < kN; ++i) dqp.b[i] = u(rng), dqp.xi_lower[i] = 0.2 * u(rng), dqp.xi_upper[i] = 0.2 * u(rng);
    for (int k = 0; k < kM; ++k) {
      dqp.J(k, 0) = 0.3 * u(rng);
      dqp.J(k, 1) = 2.0 * dqp.J(k, 0);
      dqp.J(k, 2) = 0.3 * u(rng);
      dqp.d[k] = u(rng);
    }
    auto at = [&](double t) {
      QpProblem q = p.qp;
      q.W += t * dqp.W;
      q.b += t * dqp.b;
      q.J += t * dqp.J;
      q.d += t * dqp.d;
      q.xi_lower += t * dqp.xi_lower;
      q.xi_upper += t * dqp.xi_upper;
      return q;
    };
    const double h = 1e-6;
    SoftTaskSettings fixed;  // eps constant in t (the variable damping is not differentiated)
    fixed.damping_max = fixed.epsilon;
    SoftTaskSolver s0(kN, kM, Settings(), fixed), sp(kN, kM, Settings(), fixed), sm(kN, kM, Settings(), fixed);
    const SoftTaskInfo& i0 = s0.Solve(p.qp, dqp);
    const SoftTaskInfo& ip = sp.Solve(at(h));
    const SoftTaskInfo& im = sm.Solve(at(-h));
    ASSERT_TRUE(i0.relaxed && ip.relaxed && im.relaxed);
    // Skip where the stage-2 face changes within +-h, or stage 2 gave way to x1.
    if (!i0.stage2_used || !ip.stage2_used || !im.stage2_used) continue;
    const Eigen::VectorXd fd = (sp.x() - sm.x()) / (2 * h);
    if ((sp.x() - s0.x() - (s0.x() - sm.x())).norm() > 1e-9) continue;  // kink: not smooth here
    EXPECT_LT((s0.xdot() - fd).norm(), 1e-4 * (1.0 + fd.norm())) << trial << "\nxdot " << s0.xdot().transpose()
                                                                 << "\nfd   " << fd.transpose();
    ++checked;
  }
  std::printf("[ soft_task ] sensitivity checked on %d of 20 problems\n", checked);
  EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace lvi::qp
