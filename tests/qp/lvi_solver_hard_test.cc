// The solver off the happy path: generated QPs of every hard class (tests/qp/qp_generators.h)
// checked against independent certificates (tests/qp/qp_certificate.h), m = 0 (box QPs, as
// the soft-task layer uses), the time cap and its safe answer, determinism.
#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "qp/active_set_solver.h"
#include "qp/lvi_solver.h"
#include "tests/qp/qp_certificate.h"
#include "tests/qp/qp_generators.h"
#include "tests/qp/qp_judge.h"

namespace lvi::qp {
namespace {

using testing::CertifyBoxLeastSquares;
using testing::CertifyKkt;
using testing::GeneratedQp;
using testing::GenerateHardQp;
using testing::HardClass;

constexpr double kEps = 1e-9;         // the solver's default tolerance and tolerance_rel
constexpr double kCertSlack = 1.01;   // the certificate sums in another order than the solver
constexpr int kPerClass = 3000;

Settings Exact() {
  Settings s;
  s.time_cap_us = 0.0;  // exactness, not timing: a preempted solve must not trip the cap
  return s;
}

bool InBox(const QpProblem& qp, const Eigen::VectorXd& x) {
  for (int i = 0; i < qp.n(); ++i)
    if (!(x[i] >= qp.xi_lower[i] && x[i] <= qp.xi_upper[i])) return false;
  return true;
}

// The QP with the inverted boxes replaced by their midpoints (what the contract solves).
QpProblem FixInverted(const GeneratedQp& g) {
  QpProblem qp = g.qp;
  for (int i : g.inverted) qp.xi_lower[i] = qp.xi_upper[i] = 0.5 * (g.qp.xi_lower[i] + g.qp.xi_upper[i]);
  return qp;
}

// Checks one answer of the solver on g against what the class requires. Returns "" or why not.
std::string Check(const GeneratedQp& g, const LviSolver& s, const Info& info) {
  const QpProblem& qp = g.qp;
  if (!s.x().allFinite() || !s.y().allFinite()) return "non-finite answer";
  if (!g.inverted.empty()) {
    if (info.status != Status::kInfeasible) return std::string("status ") + ToString(info.status);
    const QpProblem fixed = FixInverted(g);
    for (int i : g.inverted)
      if (s.x()[i] != fixed.xi_lower[i]) return "inverted variable not at its midpoint";
    if (!InBox(fixed, s.x())) return "outside the box";
    const testing::KktCertificate c = CertifyKkt(fixed, s.x(), s.y());
    if (!c.Passes(kEps, kCertSlack)) return "KKT of the fixed QP " + std::to_string(c.relative);
    return "";
  }
  if (!InBox(qp, s.x())) return "outside the box";
  if (!g.feasible) {
    if (info.status != Status::kInfeasible) return std::string("status ") + ToString(info.status);
    // x minimises |J x - d| over the box ...
    const double ls = CertifyBoxLeastSquares(qp, s.x());
    if (ls > 1e-8) return "box least squares not optimal " + std::to_string(ls);
    // ... and, among those points, the objective: the QP on the reachable target J x.
    QpProblem reach = qp;
    reach.d = qp.J * s.x();
    const testing::KktCertificate c = CertifyKkt(reach, s.x(), s.y());
    if (!c.Passes(kEps, kCertSlack))
      return "KKT on the reachable target " + std::to_string(c.relative);
    return "";
  }
  if (info.status != Status::kSolved) return std::string("status ") + ToString(info.status);
  const testing::KktCertificate c = CertifyKkt(qp, s.x(), s.y());
  if (!c.Passes(kEps, kCertSlack)) return "KKT residual " + std::to_string(c.relative);
  if (g.has_x) {
    // x* is unique (W > 0). A KKT point within eps is the exact minimiser of a QP whose b
    // and d are perturbed by the residuals; b -> x is 1/lambda_min(W)-Lipschitz, and the d
    // perturbation moves x by at most |J^+| |dd| times sqrt(cond W) (the W-projection).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(qp.W);
    const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().maxCoeff();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(qp.J);
    const double smin = svd.singularValues().minCoeff();
    const double n = qp.n();
    const double bound = 10.0 * std::sqrt(n) *
                         (c.dual / lmin + c.primal * std::sqrt(lmax / lmin) / smin) + 1e-12;
    const double err = (s.x() - g.x).cwiseAbs().maxCoeff();
    if (err > bound) return "x error " + std::to_string(err) + " > " + std::to_string(bound);
  }
  return "";
}

class HardClassTest : public ::testing::TestWithParam<HardClass> {};

TEST_P(HardClassTest, EveryQpMeetsItsCertificateColdAndWarm) {
  const HardClass c = GetParam();
  std::mt19937 rng(1000 + static_cast<int>(c));
  // One warm solver per size, reused across unrelated QPs (a stale warm start), and a cold one.
  std::vector<std::unique_ptr<LviSolver>> warm(11 * 7);
  int fallback = 0, failures = 0;
  for (int t = 0; t < kPerClass; ++t) {
    const GeneratedQp g = GenerateHardQp(c, rng);
    const int n = g.qp.n(), m = g.qp.m();
    LviSolver cold(n, m, Exact());
    const Info& ic = cold.Solve(g.qp);
    const std::string why = Check(g, cold, ic);
    EXPECT_EQ(why, "") << testing::ToString(c) << " #" << t << " n " << n << " m " << m
                       << " cold: phase " << ic.phase << " iterations " << ic.iterations;
    failures += !why.empty();
    fallback += ic.phase > 0;
    auto& w = warm[n * 7 + m];
    if (!w) w = std::make_unique<LviSolver>(n, m, Exact());
    const Info& iw = w->Solve(g.qp);
    const std::string why_w = Check(g, *w, iw);
    EXPECT_EQ(why_w, "") << testing::ToString(c) << " #" << t << " n " << n << " m " << m
                         << " warm: phase " << iw.phase << " iterations " << iw.iterations;
    failures += !why_w.empty();
    if (failures > 10) break;
  }
  EXPECT_EQ(failures, 0) << "of " << 2 * kPerClass << " solves";
  // Not a requirement, a record of how often the exact phases were needed.
  RecordProperty("cold_solves_past_phase0", fallback);
}

INSTANTIATE_TEST_SUITE_P(Classes, HardClassTest,
                         ::testing::ValuesIn(testing::AllHardClasses()),
                         [](const ::testing::TestParamInfo<HardClass>& p) {
                           return std::string(testing::ToString(p.param));
                         });

// Small n: the minimiser by enumeration of all 3^n active sets (KKT solved by complete
// orthogonal decomposition, so dependent active sets are handled), the feasible candidate
// with the lowest objective. Checks that the certificate above is not fooled.
TEST(LviSolverHardTest, MatchesEnumerationOnSmallHardQps) {
  std::mt19937 rng(77);
  int checked = 0;
  // Not kIllConditioned: with |J^+| up to 1e8 a point 10 units along J's weak direction meets
  // J x = d to 1e-9, so a tolerance-based enumeration cannot rank its candidates; that class
  // is checked by the certificate (EveryQpMeetsItsCertificateColdAndWarm).
  for (HardClass c : {HardClass::kRandom, HardClass::kRankDeficient, HardClass::kDegenerate,
                      HardClass::kEdgeOfReach}) {
    for (int t = 0; t < 150; ++t) {
      const int n = 2 + t % 5;  // 2..6
      const GeneratedQp g = GenerateHardQp(c, rng, n, 1 + t % std::min(3, n - 1));
      const QpProblem& qp = g.qp;
      const int m = qp.m();
      double best_f = std::numeric_limits<double>::infinity();
      Eigen::VectorXd best_x;
      int total = 1;
      for (int i = 0; i < n; ++i) total *= 3;
      for (int code = 0; code < total; ++code) {
        std::vector<int> st(n);
        int cc = code;
        for (int i = 0; i < n; ++i) {
          st[i] = cc % 3 - 1;
          cc /= 3;
        }
        // Fix the active variables, minimise over the rest subject to J x = d.
        std::vector<int> fr;
        Eigen::VectorXd xa = Eigen::VectorXd::Zero(n);
        for (int i = 0; i < n; ++i) {
          if (st[i] == 0) fr.push_back(i);
          else xa[i] = st[i] < 0 ? qp.xi_lower[i] : qp.xi_upper[i];
        }
        const int nf = static_cast<int>(fr.size());
        Eigen::MatrixXd k = Eigen::MatrixXd::Zero(nf + m, nf + m);
        Eigen::VectorXd r(nf + m);
        const Eigen::VectorXd wa = qp.W * xa + qp.b, da = qp.d - qp.J * xa;
        for (int a = 0; a < nf; ++a) {
          for (int b2 = 0; b2 < nf; ++b2) k(a, b2) = qp.W(fr[a], fr[b2]);
          for (int l = 0; l < m; ++l) k(a, nf + l) = k(nf + l, a) = qp.J(l, fr[a]);
          r[a] = -wa[fr[a]];
        }
        for (int l = 0; l < m; ++l) r[nf + l] = da[l];
        const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(k);
        const Eigen::VectorXd sol = cod.solve(r);
        Eigen::VectorXd x = xa;
        for (int a = 0; a < nf; ++a) x[fr[a]] = sol[a];
        const double scale = 1.0 + qp.d.cwiseAbs().maxCoeff() + (qp.J * x).cwiseAbs().maxCoeff();
        if ((qp.J * x - qp.d).cwiseAbs().maxCoeff() > 1e-9 * scale) continue;
        bool in = true;
        for (int i = 0; i < n; ++i)
          in = in && x[i] >= qp.xi_lower[i] - 1e-9 && x[i] <= qp.xi_upper[i] + 1e-9;
        if (!in) continue;
        const double f = 0.5 * x.dot(qp.W * x) + qp.b.dot(x);
        if (f < best_f) {
          best_f = f;
          best_x = x;
        }
      }
      ASSERT_TRUE(std::isfinite(best_f)) << testing::ToString(c) << " #" << t;
      LviSolver dut(n, m, Exact());
      ASSERT_EQ(dut.Solve(qp).status, Status::kSolved) << testing::ToString(c) << " #" << t;
      const double f = 0.5 * dut.x().dot(qp.W * dut.x()) + qp.b.dot(dut.x());
      // Objective within what the residual tolerance allows (both points are feasible to 1e-9).
      EXPECT_LE(std::abs(f - best_f), 1e-6 * (1.0 + std::abs(best_f)))
          << testing::ToString(c) << " #" << t << " f " << f << " enumerated " << best_f
          << " certificate " << CertifyKkt(qp, dut.x(), dut.y()).relative;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4 * 150);
}

TEST(LviSolverHardTest, InfeasibleAgreesWithLongProjectedGradient) {
  std::mt19937 rng(5150);
  for (int t = 0; t < 200; ++t) {
    const GeneratedQp g = GenerateHardQp(HardClass::kInfeasible, rng);
    LviSolver dut(g.qp.n(), g.qp.m(), Exact());
    ASSERT_EQ(dut.Solve(g.qp).status, Status::kInfeasible) << t;
    const double f = 0.5 * (g.qp.J * dut.x() - g.qp.d).squaredNorm();
    const double ref = testing::ProjectedGradientLeastSquares(g.qp, 4000);
    // The reference is an upper bound on the optimum: the solver may not be worse.
    EXPECT_LE(f, ref * (1.0 + 1e-9) + 1e-15) << t;
  }
}

// Near the edge the infeasibility decision and the acceptance test use one tolerance: a QP
// whose target is reachable to within it is solved, one beyond it by 10x is infeasible.
TEST(LviSolverHardTest, InfeasibilityDecisionMatchesThePrimalTolerance) {
  std::mt19937 rng(99);
  for (int t = 0; t < 300; ++t) {
    GeneratedQp g = GenerateHardQp(HardClass::kEdgeOfReach, rng);
    QpProblem& qp = g.qp;
    // Edge vertex and its outward direction, as in the generator, rebuilt here.
    const int n = qp.n(), m = qp.m();
    Eigen::VectorXd dir(m);
    for (int k = 0; k < m; ++k) dir[k] = std::sin(1.0 + 7.0 * t + 3.0 * k);
    dir /= dir.norm();
    const Eigen::VectorXd jc = qp.J.transpose() * dir;
    Eigen::VectorXd xv(n);
    for (int i = 0; i < n; ++i) xv[i] = jc[i] >= 0.0 ? qp.xi_upper[i] : qp.xi_lower[i];
    const Eigen::VectorXd dv = qp.J * xv;
    const double tol = kEps * (1.0 + dv.cwiseAbs().maxCoeff());
    qp.d = dv + 0.2 * tol * dir;  // reachable to within 0.2 tol (inf-norm): must be solved
    LviSolver a(n, m, Exact());
    const Info& ia = a.Solve(qp);
    EXPECT_EQ(ia.status, Status::kSolved) << t << " rel " << ia.relative_residual;
    qp.d = dv + 10.0 * std::sqrt(double(m)) * tol * dir;  // beyond by > 10 tol: infeasible
    LviSolver b(n, m, Exact());
    EXPECT_EQ(b.Solve(qp).status, Status::kInfeasible) << t;
  }
}

// m = 0 (box-constrained QPs, e.g. the soft-task layer's box least squares).
TEST(LviSolverHardTest, BoxOnlyQpsWithoutEqualities) {
  std::mt19937 rng(123);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 2000; ++t) {
    const int n = 1 + t % 10;
    QpProblem qp(n, 0);
    if (t % 2 == 0) {
      qp.W = testing::gen_detail::RandomW(rng, n);
      for (int i = 0; i < n; ++i) qp.b[i] = 3.0 * u(rng);
    } else {  // least squares min |A x - r|^2 + 1e-6 |x|^2 with A 4 x n, rank <= 4
      Eigen::MatrixXd a(4, n);
      Eigen::VectorXd r(4);
      for (int i = 0; i < 4; ++i) {
        r[i] = 2.0 * u(rng);
        for (int j = 0; j < n; ++j) a(i, j) = u(rng);
      }
      qp.W = a.transpose() * a + 1e-6 * Eigen::MatrixXd::Identity(n, n);
      qp.b = -a.transpose() * r;
    }
    for (int i = 0; i < n; ++i) {
      qp.xi_lower[i] = t % 7 == 0 && i == 0 ? -std::numeric_limits<double>::infinity()
                                             : -0.5 - 0.5 * std::abs(u(rng));
      qp.xi_upper[i] = 0.2 + 0.5 * std::abs(u(rng));
    }
    LviSolver dut(n, 0, Exact());
    const Info& info = dut.Solve(qp);
    ASSERT_EQ(info.status, Status::kSolved) << t;
    EXPECT_EQ(dut.y().size(), 0);
    EXPECT_TRUE(CertifyKkt(qp, dut.x(), dut.y()).Passes(kEps, kCertSlack)) << t;
    ASSERT_TRUE(InBox(qp, dut.x())) << t;
  }
  // Warm start across a moving box QP, and an inverted box with m = 0.
  QpProblem qp(3, 0);
  qp.W.setIdentity();
  qp.b << -2.0, 0.5, 0.0;
  qp.xi_lower << -1.0, 0.3, -1.0;
  qp.xi_upper << 1.0, 0.1, 1.0;  // variable 1 inverted: fixed at 0.2
  LviSolver dut(3, 0, Exact());
  EXPECT_EQ(dut.Solve(qp).status, Status::kInfeasible);
  EXPECT_DOUBLE_EQ(dut.x()[0], 1.0);
  EXPECT_DOUBLE_EQ(dut.x()[1], 0.2);
  EXPECT_DOUBLE_EQ(dut.x()[2], 0.0);
}

// The time cap: with a cap that has already passed when the second iteration would start,
// every phase stops at its first check and returns its safe answer: finite, inside the box,
// status inaccurate or max_iterations, time_capped set. (A cap of 1e-6 us trips at once.)
TEST(LviSolverHardTest, TimeCapStopsEveryPhaseWithAnInBoxAnswer) {
  std::mt19937 rng(31337);
  int capped = 0, phase1 = 0, phase2 = 0;
  for (int t = 0; t < 500; ++t) {
    const GeneratedQp g = GenerateHardQp(HardClass::kDegenerate, rng);
    for (int steps : {12, 1}) {  // 1: phase 0 ends after its one solve, the cap trips in phase 1
      Settings s;
      s.time_cap_us = 1e-6;
      s.active_set_steps = steps;
      LviSolver dut(g.qp.n(), g.qp.m(), s);
      const Info& info = dut.Solve(g.qp);
      ASSERT_TRUE(dut.x().allFinite());
      ASSERT_TRUE(InBox(g.qp, dut.x())) << t;
      if (info.status == Status::kSolved) {  // phase 0's first solve was already optimal
        EXPECT_FALSE(info.time_capped);
        EXPECT_TRUE(CertifyKkt(g.qp, dut.x(), dut.y()).Passes(kEps, kCertSlack));
        continue;
      }
      ++capped;
      EXPECT_TRUE(info.time_capped) << t;
      EXPECT_TRUE(info.status == Status::kInaccurate || info.status == Status::kMaxIterations)
          << ToString(info.status);
      phase1 += info.phase == 1;
      phase2 += info.phase == 2;
    }
  }
  EXPECT_GT(capped, 100);
  EXPECT_GT(phase1, 10);  // the cap was checked inside phase 1
  // The answer after a trip in phase 2 is feasible; check it with a cap that trips later.
  std::mt19937 rng2(4);
  int feasible_answers = 0;
  for (int t = 0; t < 300; ++t) {
    const GeneratedQp g = GenerateHardQp(HardClass::kDegenerate, rng2);
    Settings s;
    s.active_set_steps = 1;
    s.max_iterations = 3;  // the budget, deterministic, stops phase 2 the same way
    LviSolver dut(g.qp.n(), g.qp.m(), s);
    const Info& info = dut.Solve(g.qp);
    ASSERT_TRUE(InBox(g.qp, dut.x()));
    if (info.status == Status::kSolved || info.phase != 2) continue;
    EXPECT_LE(CertifyKkt(g.qp, dut.x(), Eigen::VectorXd::Zero(g.qp.m())).primal,
              1e-9 * (1.0 + g.qp.d.cwiseAbs().maxCoeff()) * 10.0);
    ++feasible_answers;
  }
  EXPECT_GT(feasible_answers, 10);
}

TEST(LviSolverHardTest, DeterministicOnHardQps) {
  for (HardClass c : testing::AllHardClasses()) {
    std::mt19937 r1(8), r2(8);
    for (int t = 0; t < 200; ++t) {
      const GeneratedQp g1 = GenerateHardQp(c, r1), g2 = GenerateHardQp(c, r2);
      LviSolver a(g1.qp.n(), g1.qp.m(), Exact()), b(g2.qp.n(), g2.qp.m(), Exact());
      a.Solve(g1.qp);
      b.Solve(g2.qp);
      for (int i = 0; i < g1.qp.n(); ++i) ASSERT_EQ(a.x()[i], b.x()[i]);
      for (int k = 0; k < g1.qp.m(); ++k) ASSERT_EQ(a.y()[k], b.y()[k]);
    }
  }
}

// HardPathsDoNotAllocate lives in lvi_solver_alloc_test.cc (it needs the malloc counter).

// ActiveSetSolver's refinement of an answer certified only inside the certificate's rounding
// floor (active_set_solver.h): the ill_conditioned stream of `lvi_qp_bench --generate
// --seed-chunk 3` (the bench's seed, 2026 + class + 7919 S), QPs #0..#2909, each solved cold
// by ActiveSetSolver with the default settings but no time cap (exactness, not timing). Every
// `solved` answer must pass the independent long-double judge (tests/qp/qp_judge.h, 1e-7, the
// bench's oracle). #2909 (n 8, m 3, cond(J) 8e7, |y| 1.3e8) was `solved` with a stationarity
// error 3.7e-7 in long double before the refinement: the oracle is the judge, not the solver.
TEST(ActiveSetSolverHardTest, IllConditionedSolvedAnswersPassTheLongDoubleJudge) {
  constexpr int kChunk = 3, kLast = 2909;
  std::mt19937 rng(2026 + static_cast<int>(HardClass::kIllConditioned) + 7919 * kChunk);
  Settings s = Exact();
  s.inverted_limits_invalid = false;
  int solved = 0, wrong = 0;
  for (int i = 0; i <= kLast; ++i) {
    const GeneratedQp g = GenerateHardQp(HardClass::kIllConditioned, rng);
    ActiveSetSolver dut(g.qp.n(), g.qp.m(), 0, s);
    if (dut.Solve(g.qp).status != Status::kSolved) continue;
    ++solved;
    const testing::Verdict v = testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L);
    if (!v.optimal) {
      ++wrong;
      ADD_FAILURE() << "#" << i << " solved but judged wrong: primal " << static_cast<double>(v.primal)
                    << " dual " << static_cast<double>(v.dual);
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(solved, kLast * 9 / 10);  // the stream is mostly solvable: the check is not vacuous
}

// No false `infeasible` near a thin reachable set (LviSolver::RunFeasibility): every QP of the
// ill_conditioned streams of `lvi_qp_bench --generate --seed-chunk 2` (#0..#4571) and
// `--seed-chunk 3` (#0..#7569) has a feasible point by construction (d = J x0, x0 at least 0.1
// inside its box), so none may end `infeasible`; each is solved cold by ActiveSetSolver
// (default settings, no time cap) and every `solved` answer must pass the independent
// long-double judge (1e-7). #4571 (n 4, m 2, cond(J) 3.6e7) and #7569 (cond 1.3e7) ended
// `infeasible` before the retry: phase 1 stopped 5.8e-9 / 1.6e-8 from d against a tolerance
// of ~1e-9, on a face whose least-squares steps all pointed out of the box.
TEST(ActiveSetSolverHardTest, ThinReachableSetsAreNeverCalledInfeasible) {
  Settings s = Exact();
  s.inverted_limits_invalid = false;
  int solved = 0, wrong = 0, false_infeasible = 0, total = 0;
  for (const auto& [chunk, last] : {std::pair{2, 4571}, std::pair{3, 7569}}) {
    std::mt19937 rng(2026 + static_cast<int>(HardClass::kIllConditioned) + 7919 * chunk);
    for (int i = 0; i <= last; ++i, ++total) {
      const GeneratedQp g = GenerateHardQp(HardClass::kIllConditioned, rng);
      ASSERT_TRUE(g.feasible);
      ActiveSetSolver dut(g.qp.n(), g.qp.m(), 0, s);
      const Status status = dut.Solve(g.qp).status;
      if (status == Status::kInfeasible) {
        ++false_infeasible;
        ADD_FAILURE() << "chunk " << chunk << " #" << i << ": infeasible, but d = J x0 with x0 in the box";
      }
      if (status != Status::kSolved) continue;
      ++solved;
      const testing::Verdict v = testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L);
      if (!v.optimal) {
        ++wrong;
        ADD_FAILURE() << "chunk " << chunk << " #" << i << " solved but judged wrong";
      }
    }
  }
  EXPECT_EQ(false_infeasible, 0);
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(solved, total * 99 / 100);  // the streams are solvable: the check is not vacuous
}

// Regression check of the proximal loop's refinement (ActiveSetSolver::Refine on the free
// variables and active rows, active_set_solver.h): one proximal step on W + rho I ends on the
// minimiser's active set with a stationarity error rho (x_1 - x_0) on the original QP, and one
// Newton step on that set's KKT system (fixed bounds held, inactive rows' multipliers zero)
// removes it, so every QP that enters the loop leaves it certified after one step. The
// semidefinite (rows, bounds active) and null_space_pd (no box) streams of `lvi_qp_bench
// --generate --seed-chunk 1` (the bench's seeds, 4046 + class + 7919 S), the first 300 each,
// cold, no time cap: every answer `solved` and judged right by the independent long-double
// judge (1e-7), and no proximal run longer than one step. Measured before this test: without
// the refinement 192 of the 214 semidefinite runs among the first 500 take 2 steps (null_space_pd: all 500),
// with the fixed bounds left free in it 120.
TEST(ActiveSetSolverHardTest, ProximalLoopEndsCertifiedAfterOneStepWithRefinement) {
  constexpr int kChunk = 1, kCount = 300;
  for (testing::RowClass c : {testing::RowClass::kSemidefinite, testing::RowClass::kNullSpacePd}) {
    std::mt19937 rng(4046 + static_cast<int>(c) + 7919 * kChunk);
    int in_loop = 0, with_bounds = 0;
    for (int i = 0; i < kCount; ++i) {
      const GeneratedQp g = testing::GenerateRowClassQp(c, rng);
      ActiveSetSolver dut(g.qp.n(), g.qp.m(), g.qp.r(), Exact());
      const Info& info = dut.Solve(g.qp);
      ASSERT_EQ(info.status, Status::kSolved) << testing::ToString(c) << " #" << i;
      const testing::Verdict v = testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L);
      EXPECT_TRUE(v.optimal) << testing::ToString(c) << " #" << i << " primal "
                             << static_cast<double>(v.primal) << " dual " << static_cast<double>(v.dual);
      if (info.proximal_iterations == 0) continue;
      ++in_loop;
      bool at_bound = false;  // the refined x on a bound: Refine's fixed variables are exercised
      for (int j = 0; j < g.qp.n(); ++j)
        at_bound |= dut.x()[j] == g.qp.xi_lower[j] || dut.x()[j] == g.qp.xi_upper[j];
      with_bounds += at_bound;
      EXPECT_EQ(info.proximal_iterations, 1) << testing::ToString(c) << " #" << i;
    }
    EXPECT_GT(in_loop, kCount / 4) << testing::ToString(c);  // the loop is exercised
    if (c == testing::RowClass::kSemidefinite) {
      EXPECT_GT(with_bounds, 0);  // with fixed bounds
    }
  }
}

// Phase 2's Schur steps (lvi_solver.cc SchurSolve: each working set's KKT system by the Schur
// complement of its fixed bounds in the all-free KKT matrix, factorised once per walk). The
// one_sided_rows and half_absent_box streams of `lvi_qp_bench --generate --seed-chunk 7` (the
// bench's seeds), the first 600 each, solved cold by LviSolver (lifted, n + r <= 14), no
// time cap: the walks long enough to take Schur steps (from their fifth) end accepted by them
// (a walk that does not is redone from scratch, which would hide a wrong Schur step: redos are
// counted, and must be none), and every `solved` is judged right by the independent
// long-double judge (1e-7). Not vacuous: at least 20 such walks.
TEST(ActiveSetSolverHardTest, LongPhaseTwoWalksEndAcceptedBySchurSteps) {
  constexpr int kChunk = 7, kCount = 600;
  long walks = 0, redos = 0;
  int solved = 0, wrong = 0, total = 0;
  for (testing::RowClass c : {testing::RowClass::kOneSidedRows, testing::RowClass::kHalfAbsentBox}) {
    std::mt19937 rng(4046 + static_cast<int>(c) + 7919 * kChunk);
    for (int i = 0; i < kCount; ++i, ++total) {
      const GeneratedQp g = testing::GenerateRowClassQp(c, rng);
      ASSERT_TRUE(g.feasible && g.bounded);
      LviSolver dut(g.qp.n(), g.qp.m(), g.qp.r(), Exact());
      const Status status = dut.Solve(g.qp).status;
      walks += dut.schur_walks();
      redos += dut.schur_redos();
      if (status != Status::kSolved) continue;
      ++solved;
      if (!testing::Judge(g.qp, dut.x(), dut.y(), dut.lambda(), 1e-7L).optimal) {
        ++wrong;
        ADD_FAILURE() << testing::ToString(c) << " #" << i << " solved but judged wrong";
      }
    }
  }
  EXPECT_GE(walks, 20);
  EXPECT_EQ(redos, 0) << "of " << walks << " Schur walks";
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(solved, total * 99 / 100);
}

}  // namespace
}  // namespace lvi::qp
