// Two benchmarks of the LVI solver (docs/SOLVER.md):
//  * sequences: the PUMA560 straight-line task (docs/SOLVER.md "Benchmark") integrated in
//    process at 1 kHz for 10 s with each scheme, recording every tick's QP; each sequence is
//    solved tick by tick, warm-started, by the LVI solver and the peers (qpOASES with its
//    default, MPC and reliable options, ProxQP with native box constraints), and every answer
//    is checked by the same KKT test (RelativeKkt below);
//  * --generate N: N generated QPs of each hard class (tests/qp/qp_generators.h: the r = 0
//    classes and issue 20's row classes), each solved cold by ActiveSetSolver with its default
//    settings (time cap on); per class: statuses, wrong "solved" (tests/qp/qp_judge.h, long
//    double), false infeasible / unbounded, median / p99 / max microseconds (fastest of 3
//    cold solves). --seed-chunk S picks disjoint seeds (chunked 10^6 runs), --class NAME one
//    class, --slowest K lists each class's K slowest QPs (what phases, iterations, KKT
//    solves and proximal steps they took), --index I solves (and re-times) QP #I only. Markdown table on stdout, failures (and the
//    slowest) on stderr, JSON in --out.
//
// lvi_qp_bench [--out FILE.json] [--repeats N] [--frame tool0|wrist_center]
//              [--generate N [--seed-chunk S] [--class NAME] [--slowest K] [--index I]]
//              [--time-cap-us X] [--solver-clock]
// The sequences' LVI solves run with Settings::measure_solve_time = false (the bench times
// each call itself, as it does the peers, which do not time themselves either); --solver-clock
// turns the solver's own two clock reads (Info::solve_us, the controller's setting) back on.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "model/arm_model.h"
#include "qp/active_set_solver.h"
#include "qp/lvi_solver.h"
#include "qp/schemes.h"
#include "tests/qp/qp_certificate.h"
#include "tests/qp/qp_generators.h"
#include "tests/qp/qp_judge.h"

#ifdef LVI_HAVE_QPOASES
#include <qpOASES.hpp>
#endif
#ifdef LVI_HAVE_PROXSUITE
#include <proxsuite/proxqp/dense/dense.hpp>
#endif

namespace {

using lvi::qp::QpProblem;
using Clock = std::chrono::steady_clock;

struct Sequence {
  std::string name;
  std::vector<QpProblem> qps;
  int ticks_with_active_bounds = 0;
  int active_set_changes = 0;
  int infeasible = 0;
};

// The one KKT test every solver's answer is checked with (written here from the definition,
// independent of the solvers): primal max(|J x - d|, box violation), stationarity
// |x - P_box(x - nu)| with nu = W x + b - J'y; relative = max(primal / (1 + max(|Jx|, |d|)),
// stationarity / (1 + max(|Wx|, |b|, |J'y|))); `pass` when both are within
// 1e-9 (1 + scale) plus the rounding floor 4 (n + m + 1) eps (sum of |terms|) of their rows.
struct Kkt {
  double absolute = 0.0, relative = 0.0;
  bool pass = false;
};

Kkt RelativeKkt(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const int n = qp.n(), m = qp.m();
  const double er = 4.0 * (n + m + 1) * std::numeric_limits<double>::epsilon(), eps = 1e-9;
  double p = 0.0, s = 0.0, jx_max = 0.0, d_max = 0.0, wx_max = 0.0, b_max = 0.0, jty_max = 0.0;
  double pfloor = 0.0, dfloor = 0.0;
  for (int k = 0; k < m; ++k) {
    double jx = 0.0, a = std::abs(qp.d[k]);
    for (int j = 0; j < n; ++j) {
      jx += qp.J(k, j) * x[j];
      a += std::abs(qp.J(k, j) * x[j]);
    }
    p = std::max(p, std::abs(jx - qp.d[k]));
    jx_max = std::max(jx_max, std::abs(jx));
    d_max = std::max(d_max, std::abs(qp.d[k]));
    pfloor = std::max(pfloor, er * a);
  }
  for (int i = 0; i < n; ++i) {
    double wx = 0.0, jty = 0.0, a = std::abs(qp.b[i]);
    for (int j = 0; j < n; ++j) {
      wx += qp.W(i, j) * x[j];
      a += std::abs(qp.W(i, j) * x[j]);
    }
    for (int k = 0; k < m; ++k) {
      jty += qp.J(k, i) * y[k];
      a += std::abs(qp.J(k, i) * y[k]);
    }
    const double nu = wx + qp.b[i] - jty;
    s = std::max(s, std::abs(x[i] - std::clamp(x[i] - nu, qp.xi_lower[i], qp.xi_upper[i])));
    p = std::max({p, qp.xi_lower[i] - x[i], x[i] - qp.xi_upper[i]});
    wx_max = std::max(wx_max, std::abs(wx));
    b_max = std::max(b_max, std::abs(qp.b[i]));
    jty_max = std::max(jty_max, std::abs(jty));
    dfloor = std::max(dfloor, er * a);
  }
  const double ps = std::max(jx_max, d_max), ds = std::max({wx_max, b_max, jty_max});
  Kkt r;
  r.absolute = std::max(p, s);
  r.relative = std::max(p / (1.0 + ps), s / (1.0 + ds));
  r.pass = p <= eps * (1.0 + ps) + pfloor && s <= eps * (1.0 + ds) + dfloor;
  if (!x.allFinite() || !y.allFinite()) r = Kkt{INFINITY, INFINITY, false};
  return r;
}

Sequence Record(const lvi::model::Model& model, int frame, lvi::qp::Scheme scheme, bool tight) {
  using namespace lvi;
  Sequence seq;
  seq.name = std::string(qp::ToString(scheme)) + (tight ? "_tight" : "");
  qp::SchemeSettings ss;
  ss.kp = qp::IsVelocityLevel(scheme) ? 20.0 : 400.0;
  ss.kd = 40.0;
  qp::JointLimits lim = qp::JointLimits::FromModel(model);
  if (tight) {  // bounds active for part of the task
    lim.qd_max.setConstant(0.3);
    lim.qdd_max.setConstant(0.25);
  }
  model::Data data(model);
  const int n = model.nq;
  Eigen::VectorXd q(n), qd = Eigen::VectorXd::Zero(n), qdd = Eigen::VectorXd::Zero(n);
  q << 0.0, M_PI / 4, -5 * M_PI / 6, 0.0, 0.0, 0.0;
  model::ComputeAll(model, data, frame, q, qd);
  const Eigen::Vector3d p0 = data.p, dir = Eigen::Vector3d(-0.8, 0.8, 0.0);
  const double T = 10.0, dt = 1e-3, L = dir.norm();
  const Eigen::Vector3d u = dir / L;
  qp::QpProblem prob(n, 3);
  qp::LviSolver solver(n, 3);
  std::vector<int> prev_active(n, 0);
  for (int tick = 0; tick < 10000; ++tick) {
    const double t = tick * dt, w = 2 * M_PI / T;
    qp::TaskReference ref;
    ref.r = p0 + u * L * (t / T - std::sin(w * t) / (2 * M_PI));
    ref.rd = u * L * (1.0 / T - std::cos(w * t) / T);
    ref.rdd = u * L * (w * std::sin(w * t) / T);
    model::ComputeAll(model, data, frame, q, qd);
    qp::BuildQp(scheme, ss, lim, data, q, qd, ref, prob);
    seq.qps.push_back(prob);
    const auto& info = solver.Solve(prob);
    if (info.status == qp::Status::kInfeasible) ++seq.infeasible;
    int active = 0;
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const double x = solver.x()[i];
      const int s = x <= prob.xi_lower[i] + 1e-12 ? -1 : (x >= prob.xi_upper[i] - 1e-12 ? 1 : 0);
      active += s != 0;
      changed |= s != prev_active[i];
      prev_active[i] = s;
    }
    seq.ticks_with_active_bounds += active > 0;
    seq.active_set_changes += changed;
    if (qp::IsVelocityLevel(scheme)) {
      q += dt * solver.x();
      qd = solver.x();
    } else {
      qd += dt * solver.x();
      q += dt * qd;
    }
  }
  return seq;
}

struct Stats {
  double median = 0, p99 = 0, max = 0, worst_residual = 0;  // worst relative KKT residual
  long iterations = 0;
  int failures = 0;
  int max_iterations_per_tick = 0;  // LVI only: the largest Info.iterations of one solve
  int not_solved = 0;               // LVI only: ticks with a status other than solved/infeasible
  int phase_ticks[4] = {0, 0, 0, 0};  // LVI only: ticks by the last phase run (Info::phase)
};

Stats Summarise(std::vector<double>& t) {
  Stats s;
  std::sort(t.begin(), t.end());
  s.median = t[t.size() / 2];
  s.p99 = t[std::min(t.size() - 1, static_cast<size_t>(0.99 * t.size()))];
  s.max = t.back();
  return s;
}

Stats RunOurs(const Sequence& seq, int repeats, const lvi::qp::Settings& settings) {
  std::vector<double> times;
  Stats agg;
  for (int r = 0; r < repeats; ++r) {
    lvi::qp::ActiveSetSolver solver(6, 3, 0, settings);
    for (const auto& qp : seq.qps) {
      const auto t0 = Clock::now();
      const auto& info = solver.Solve(qp);
      const auto t1 = Clock::now();
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0) {
        agg.iterations += info.iterations;
        agg.max_iterations_per_tick = std::max(agg.max_iterations_per_tick, info.iterations);
        agg.not_solved += info.status != lvi::qp::Status::kSolved &&
                          info.status != lvi::qp::Status::kInfeasible;
        agg.phase_ticks[std::min(info.phase, 3)]++;  // (phase 4, proximal, counted as 3)
        if (info.status != lvi::qp::Status::kInfeasible) {
          const Kkt k = RelativeKkt(qp, solver.x(), solver.y());
          agg.worst_residual = std::max(agg.worst_residual, k.relative);
          agg.failures += !k.pass;
        }
      }
    }
  }
  Stats s = Summarise(times);
  s.iterations = agg.iterations;
  s.worst_residual = agg.worst_residual;
  s.failures = agg.failures;
  s.max_iterations_per_tick = agg.max_iterations_per_tick;
  s.not_solved = agg.not_solved;
  for (int k = 0; k < 4; ++k) s.phase_ticks[k] = agg.phase_ticks[k];
  return s;
}

#ifdef LVI_HAVE_QPOASES
// variant: "default" (qpOASES::Options() as constructed), "mpc" (setToMPC, its real-time
// set) or "reliable" (setToReliable). Accuracy is checked on the ticks the LVI solver
// reports feasible (`feasible`); an infeasible QP has no KKT point.
Stats RunQpOases(const Sequence& seq, int repeats, const std::string& variant,
                 const std::vector<char>& feasible) {
  using namespace qpOASES;
  std::vector<double> times;
  Stats agg;
  const int n = 6, m = 3;
  for (int r = 0; r < repeats; ++r) {
    SQProblem solver(n, m);
    Options opt;
    if (variant == "mpc") opt.setToMPC();
    if (variant == "reliable") opt.setToReliable();
    opt.printLevel = PL_NONE;
    solver.setOptions(opt);
    bool first = true;
    real_t H[36], g[6], A[18], lb[6], ub[6], lbA[3], ubA[3], x[6], dual[9];
    for (size_t t = 0; t < seq.qps.size(); ++t) {
      const auto& qp = seq.qps[t];
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) H[i * n + j] = qp.W(i, j);
        g[i] = qp.b[i];
        lb[i] = qp.xi_lower[i];
        ub[i] = qp.xi_upper[i];
      }
      for (int k = 0; k < m; ++k) {
        for (int j = 0; j < n; ++j) A[k * n + j] = qp.J(k, j);
        lbA[k] = ubA[k] = qp.d[k];
      }
      int_t nwsr = 200;
      const auto t0 = Clock::now();
      returnValue rv = first ? solver.init(H, g, A, lb, ub, lbA, ubA, nwsr)
                             : solver.hotstart(H, g, A, lb, ub, lbA, ubA, nwsr);
      if (rv != SUCCESSFUL_RETURN) {  // qpOASES's own recovery: a fresh init next tick
        solver.reset();
        first = true;
      } else {
        first = false;
      }
      solver.getPrimalSolution(x);
      const auto t1 = Clock::now();
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0) {
        solver.getDualSolution(dual);
        Eigen::VectorXd ex(n), ey(m);
        for (int i = 0; i < n; ++i) ex[i] = x[i];
        for (int k = 0; k < m; ++k) ey[k] = dual[n + k];  // H x + g = A' yA + yB
        if (feasible[t]) {
          const Kkt k = RelativeKkt(qp, ex, ey);
          agg.worst_residual = std::max(agg.worst_residual, k.relative);
          agg.failures += !k.pass;
        }
        agg.not_solved += rv != SUCCESSFUL_RETURN;
        agg.iterations += nwsr;
      }
    }
  }
  Stats s = Summarise(times);
  s.iterations = agg.iterations;
  s.worst_residual = agg.worst_residual;
  s.failures = agg.failures;
  s.not_solved = agg.not_solved;
  return s;
}
#endif

#ifdef LVI_HAVE_PROXSUITE
// ProxQP 0.8 dense with its native box constraints (box_constraints = true, no C matrix),
// eps_abs = eps_rel = 1e-9 (its relative criterion is the same form as ours), warm start
// from the previous result, max_iter 200 (outer loop).
Stats RunProxQp(const Sequence& seq, int repeats, const std::vector<char>& feasible) {
  namespace pq = proxsuite::proxqp;
  std::vector<double> times;
  Stats agg;
  const int n = 6, m = 3;
  for (int r = 0; r < repeats; ++r) {
    pq::dense::QP<double> solver(n, m, 0, true);
    solver.settings.eps_abs = 1e-9;
    solver.settings.eps_rel = 1e-9;
    // Bounded as before: on an infeasible tick ProxQP runs its outer loop to this cap (with
    // the default 10000 a _tight sequence takes many minutes).
    solver.settings.max_iter = 200;
    solver.settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    solver.settings.verbose = false;
    const Eigen::MatrixXd C(0, n);
    const Eigen::VectorXd l(0), u(0);
    bool first = true;
    for (size_t t = 0; t < seq.qps.size(); ++t) {
      const auto& qp = seq.qps[t];
      const auto t0 = Clock::now();
      if (first) {
        solver.init(qp.W, qp.b, qp.J, qp.d, C, l, u, qp.xi_lower, qp.xi_upper);
      } else {
        solver.update(qp.W, qp.b, qp.J, qp.d, C, l, u, qp.xi_lower, qp.xi_upper);
      }
      solver.solve();
      const auto t1 = Clock::now();
      first = false;
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0) {
        // ProxQP: H x + g + A' y + z_box = 0, so our y (W x + b - J' y = nu) is -y.
        const Eigen::VectorXd ey = -solver.results.y;
        if (feasible[t]) {
          const Kkt k = RelativeKkt(qp, solver.results.x, ey);
          agg.worst_residual = std::max(agg.worst_residual, k.relative);
          agg.failures += !k.pass;
        }
        agg.not_solved += solver.results.info.status != pq::QPSolverOutput::PROXQP_SOLVED;
        agg.iterations += solver.results.info.iter;
      }
    }
  }
  Stats s = Summarise(times);
  s.iterations = agg.iterations;
  s.worst_residual = agg.worst_residual;
  s.failures = agg.failures;
  s.not_solved = agg.not_solved;
  return s;
}
#endif

// --generate: n_per_class QPs of each hard class, each solved cold with default settings.
// One table for every class (the r = 0 classes of GenerateHardQp and issue 20's row classes of
// GenerateRowClassQp). "wrong solved" = status solved and tests/qp/qp_judge.h (long double,
// independent of the solver's certificate) rejects the answer, or the QP is infeasible or
// unbounded by construction; "false infeasible" / "false unbounded" = that status for a QP
// that is feasible / bounded by construction; "as required" = the answer the class requires
// (r = 0 classes: status and the bench's RelativeKkt on the right QP, as before issue 20;
// row classes: solved and judged right, infeasible, or unbounded, by construction).
// seed_chunk S seeds class c's generator with base + c + 7919 S (S = 0: the historical seeds),
// so a 10^6 run can be split into chunks that are each reproducible alone.
struct GenTally {
  int qps = 0, solved = 0, wrong = 0, inaccurate = 0, maxit = 0, infeasible = 0, unbounded = 0;
  int false_infeasible = 0, false_unbounded = 0, required = 0, past_phase0 = 0, capped = 0;
  double worst_kkt = 0.0, slowest_us = -1.0;
  int slowest = -1;
  double retimed_us = -1.0;  // Retime: the largest re-timed cost, and its QP
  int retimed = -1;
  std::vector<double> times;
  // --slowest K: per QP what explains its time (phases, iterations, KKT solves, proximal steps).
  struct Solve {
    double us;
    int index, n, m, r, phase, iterations, kkt_solves, proximal;
    lvi::qp::Status status;
    bool capped;
  };
  std::vector<Solve> solves;
  std::vector<std::string> failures;  // the first few, to reproduce
};

void NoteFailure(GenTally& t, int index, const lvi::qp::QpProblem& qp, const lvi::qp::Info& info,
                 const char* what) {
  if (t.failures.size() >= 8) return;
  t.failures.push_back("#" + std::to_string(index) + " n " + std::to_string(qp.n()) + " m " +
                       std::to_string(qp.m()) + " r " + std::to_string(qp.r()) + " status " +
                       lvi::qp::ToString(info.status) + " phase " + std::to_string(info.phase) +
                       ": " + what);
}

// Solves g cold three times (the fastest counts: preemption on the shared machine is not the
// solver's time), then judges the answer into t.
void SolveAndJudge(const lvi::qp::testing::GeneratedQp& g, lvi::qp::ActiveSetSolver& s, int index,
                   bool hard_class, GenTally& t) {
  using namespace lvi::qp;
  namespace tq = lvi::qp::testing;
  double best_us = INFINITY;
  for (int rep = 0; rep < 3; ++rep) {
    s.Reset();
    const auto t0 = Clock::now();
    s.Solve(g.qp);
    const auto t1 = Clock::now();
    best_us = std::min(best_us, std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  if (best_us > t.slowest_us) t.slowest_us = best_us, t.slowest = index;
  t.times.push_back(best_us);
  ++t.qps;
  const Info& info = s.info();
  t.solves.push_back({best_us, index, g.qp.n(), g.qp.m(), g.qp.r(), info.phase, info.iterations,
                      info.kkt_solves, info.proximal_iterations, info.status, info.time_capped});
  t.past_phase0 += info.phase > 0;
  t.capped += info.time_capped;
  bool required = false;
  switch (info.status) {
    case Status::kSolved: {
      ++t.solved;
      const bool right = g.feasible && g.bounded && g.inverted.empty() &&
                         tq::Judge(g.qp, s.x(), s.y(), s.lambda(), 1e-7L).optimal;
      if (!right) {
        ++t.wrong;
        NoteFailure(t, index, g.qp, info, "wrong solved");
      }
      required = right;
      break;
    }
    case Status::kInaccurate: ++t.inaccurate; NoteFailure(t, index, g.qp, info, "inaccurate"); break;
    case Status::kMaxIterations: ++t.maxit; NoteFailure(t, index, g.qp, info, "max_iterations"); break;
    case Status::kInfeasible:
      ++t.infeasible;
      if (g.feasible && g.inverted.empty()) {
        ++t.false_infeasible;
        NoteFailure(t, index, g.qp, info, "false infeasible");
      }
      required = !g.feasible || !g.inverted.empty();
      break;
    case Status::kUnbounded:
      ++t.unbounded;
      if (g.bounded) {
        ++t.false_unbounded;
        NoteFailure(t, index, g.qp, info, "false unbounded");
      }
      required = !g.bounded;
      break;
    case Status::kInvalidInput: NoteFailure(t, index, g.qp, info, "invalid_input"); break;
  }
  if (hard_class) {
    // The r = 0 classes' requirement, as before (RelativeKkt on the right QP).
    QpProblem ref = g.qp;
    bool ok = true;
    if (!g.inverted.empty()) {
      for (int i : g.inverted)
        ref.xi_lower[i] = ref.xi_upper[i] = 0.5 * (g.qp.xi_lower[i] + g.qp.xi_upper[i]);
      ok = info.status == Status::kInfeasible;
      for (int i : g.inverted) ok = ok && s.x()[i] == ref.xi_lower[i];
    } else if (!g.feasible) {
      ok = info.status == Status::kInfeasible && tq::CertifyBoxLeastSquares(g.qp, s.x()) <= 1e-8;
      ref.d = g.qp.J * s.x();
    } else {
      ok = info.status == Status::kSolved;
    }
    const Kkt k = RelativeKkt(ref, s.x(), s.y());
    t.worst_kkt = std::max(t.worst_kkt, k.relative);
    required = ok && k.pass;
  }
  t.required += required;
}

// Re-timing of a class's slowest QPs: the slowest kRetimeShare of them by the first pass (at
// least kRetimeMin), each the fastest of kRetimeRepeats cold solves. The first pass's fastest
// of 3 stays preempted when all three repeats are (a shared or loaded machine); this is what
// those QPs cost. The largest goes into t.retimed_us / t.retimed.
constexpr double kRetimeShare = 0.01;
constexpr int kRetimeMin = 20;
constexpr int kRetimeRepeats = 30;

template <class SolverFor>
void Retime(const std::vector<lvi::qp::testing::GeneratedQp>& qps, SolverFor solver_for,
            GenTally& t) {
  std::vector<std::pair<double, int>> order;
  order.reserve(t.solves.size());
  for (const GenTally::Solve& q : t.solves) order.push_back({q.us, q.index});
  const int k = std::min<int>(static_cast<int>(order.size()),
                              std::max(kRetimeMin, static_cast<int>(kRetimeShare * order.size())));
  std::partial_sort(order.begin(), order.begin() + k, order.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  for (int i = 0; i < k; ++i) {
    const lvi::qp::testing::GeneratedQp& g = qps[static_cast<size_t>(order[i].second)];
    lvi::qp::ActiveSetSolver& s = solver_for(g);
    double best_us = INFINITY;
    for (int rep = 0; rep < kRetimeRepeats; ++rep) {
      s.Reset();
      const auto t0 = Clock::now();
      s.Solve(g.qp);
      best_us = std::min(best_us, std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    if (best_us > t.retimed_us) t.retimed_us = best_us, t.retimed = order[i].second;
  }
}

// The k slowest QPs of t, slowest first, on stderr (one line each), and as JSON.
nlohmann::json PrintSlowest(const char* name, GenTally& t, int k) {
  nlohmann::json out = nlohmann::json::array();
  k = std::min<int>(k, static_cast<int>(t.solves.size()));
  std::partial_sort(t.solves.begin(), t.solves.begin() + k, t.solves.end(),
                    [](const GenTally::Solve& a, const GenTally::Solve& b) { return a.us > b.us; });
  for (int i = 0; i < k; ++i) {
    const GenTally::Solve& q = t.solves[static_cast<size_t>(i)];
    std::fprintf(stderr,
                 "%s slowest %d: #%d %.1f us n %d m %d r %d status %s phase %d iterations %d "
                 "kkt_solves %d proximal %d%s\n",
                 name, i + 1, q.index, q.us, q.n, q.m, q.r, lvi::qp::ToString(q.status), q.phase,
                 q.iterations, q.kkt_solves, q.proximal, q.capped ? " time_capped" : "");
    out.push_back({{"index", q.index}, {"us", q.us}, {"n", q.n}, {"m", q.m}, {"r", q.r},
                   {"status", lvi::qp::ToString(q.status)}, {"phase", q.phase},
                   {"iterations", q.iterations}, {"kkt_solves", q.kkt_solves},
                   {"proximal_iterations", q.proximal}, {"time_capped", q.capped}});
  }
  return out;
}

nlohmann::json PrintTally(const char* name, GenTally& t) {
  const int slowest = t.slowest;
  const Stats st = Summarise(t.times);
  const std::string where = slowest >= 0 ? " (#" + std::to_string(slowest) + ")" : "";
  const std::string rwhere = t.retimed >= 0 ? " (#" + std::to_string(t.retimed) + ")" : "";
  std::printf("| %s | %d | %d | %d | %d | %d | %d | %d | %d | %d | %d | %.2f | %.2f | %.1f%s | %.1f%s | %d | %d |\n",
              name, t.qps, t.solved, t.wrong, t.inaccurate, t.maxit, t.infeasible, t.unbounded,
              t.false_infeasible, t.false_unbounded, t.required, st.median, st.p99, st.max,
              where.c_str(), t.retimed_us, rwhere.c_str(), t.past_phase0, t.capped);
  std::fflush(stdout);
  for (const std::string& f : t.failures) std::fprintf(stderr, "%s: %s\n", name, f.c_str());
  return {{"qps", t.qps},
          {"solved", t.solved},
          {"wrong_solved", t.wrong},
          {"inaccurate", t.inaccurate},
          {"max_iterations", t.maxit},
          {"infeasible", t.infeasible},
          {"unbounded", t.unbounded},
          {"false_infeasible", t.false_infeasible},
          {"false_unbounded", t.false_unbounded},
          {"as_required", t.required},
          {"max_relative_kkt", t.worst_kkt},
          {"median_us", st.median},
          {"p99_us", st.p99},
          {"max_us", st.max},
          {"slowest_index", slowest},
          {"max_retimed_us", t.retimed_us},
          {"max_retimed_index", t.retimed},
          {"past_phase0", t.past_phase0},
          {"time_capped", t.capped},
          {"failures", t.failures}};
}

nlohmann::json RunGenerated(int n_per_class, double time_cap_us, int seed_chunk,
                            const std::string& only_class, int slowest_k, int only_index) {
  using namespace lvi::qp;
  namespace tq = lvi::qp::testing;
  nlohmann::json out;
  std::printf("| class | QPs | solved | wrong solved | inaccurate | max_iterations | infeasible | "
              "unbounded | false infeasible | false unbounded | as required | median us | p99 us | "
              "max us (QP) | max re-timed us (QP) | past phase 0 | time capped |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  GenTally total;
  auto add_total = [&](const GenTally& t) {
    total.qps += t.qps, total.solved += t.solved, total.wrong += t.wrong;
    total.inaccurate += t.inaccurate, total.maxit += t.maxit, total.infeasible += t.infeasible;
    total.unbounded += t.unbounded, total.false_infeasible += t.false_infeasible;
    total.false_unbounded += t.false_unbounded, total.required += t.required;
    total.past_phase0 += t.past_phase0, total.capped += t.capped;
    total.worst_kkt = std::max(total.worst_kkt, t.worst_kkt);
    total.retimed_us = std::max(total.retimed_us, t.retimed_us);
    total.times.insert(total.times.end(), t.times.begin(), t.times.end());
  };
  const auto make_settings = [&] {
    Settings st;
    if (time_cap_us >= 0.0) st.time_cap_us = time_cap_us;
    st.inverted_limits_invalid = false;  // the inverted class checks the midpoint rule
    return st;
  };
  for (tq::HardClass c : tq::AllHardClasses()) {
    if (!only_class.empty() && only_class != tq::ToString(c)) continue;
    std::mt19937 rng(2026 + static_cast<int>(c) + 7919 * seed_chunk);
    std::map<int, std::unique_ptr<ActiveSetSolver>> pool;
    GenTally t;
    t.times.reserve(n_per_class);
    std::vector<tq::GeneratedQp> qps;
    const auto solver_for = [&](const tq::GeneratedQp& g) -> ActiveSetSolver& {
      auto& s = pool[g.qp.n() * 16 + g.qp.m()];
      if (!s) s = std::make_unique<ActiveSetSolver>(g.qp.n(), g.qp.m(), 0, make_settings());
      return *s;
    };
    for (int i = 0; i < n_per_class && (only_index < 0 || i <= only_index); ++i) {
      qps.push_back(tq::GenerateHardQp(c, rng));
      if (only_index >= 0 && i != only_index) continue;  // --index: that QP only
      SolveAndJudge(qps.back(), solver_for(qps.back()), i, true, t);
    }
    Retime(qps, solver_for, t);
    add_total(t);
    out[tq::ToString(c)] = PrintTally(tq::ToString(c), t);
    if (slowest_k > 0) out[tq::ToString(c)]["slowest"] = PrintSlowest(tq::ToString(c), t, slowest_k);
  }
  for (tq::RowClass c : tq::AllRowClasses()) {
    if (!only_class.empty() && only_class != tq::ToString(c)) continue;
    std::mt19937 rng(4046 + static_cast<int>(c) + 7919 * seed_chunk);
    std::map<int, std::unique_ptr<ActiveSetSolver>> pool;
    GenTally t;
    t.times.reserve(n_per_class);
    std::vector<tq::GeneratedQp> qps;
    const auto solver_for = [&](const tq::GeneratedQp& g) -> ActiveSetSolver& {
      auto& s = pool[(g.qp.n() * 16 + g.qp.m()) * 16 + g.qp.r()];
      if (!s) s = std::make_unique<ActiveSetSolver>(g.qp.n(), g.qp.m(), g.qp.r(), make_settings());
      return *s;
    };
    for (int i = 0; i < n_per_class && (only_index < 0 || i <= only_index); ++i) {
      qps.push_back(tq::GenerateRowClassQp(c, rng));
      if (only_index >= 0 && i != only_index) continue;  // --index: that QP only
      SolveAndJudge(qps.back(), solver_for(qps.back()), i, false, t);
    }
    Retime(qps, solver_for, t);
    add_total(t);
    out[tq::ToString(c)] = PrintTally(tq::ToString(c), t);
    if (slowest_k > 0) out[tq::ToString(c)]["slowest"] = PrintSlowest(tq::ToString(c), t, slowest_k);
  }
  if (total.qps == 0) throw std::runtime_error("--class: no generated class named '" + only_class + "'");
  out["total"] = PrintTally("**all**", total);
  out["seed_chunk"] = seed_chunk;
  return out;
}

nlohmann::json ToJson(const Stats& s) {
  return {{"median_us", s.median},         {"p99_us", s.p99},
          {"max_us", s.max},               {"iterations_total", s.iterations},
          {"worst_relative_kkt", s.worst_residual}, {"ticks_failing_kkt", s.failures},
          {"ticks_not_solved_by_own_status", s.not_solved}};
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "qp_bench.json", frame_name = "tool0";
  int repeats = 3;
  bool ingredients = false;
  bool peers = true;
  std::string only;  // run just this sequence (e.g. "mtn" or "mke_tight")
  bool solver_clock = false;  // --solver-clock: the sequences' solves measure Info::solve_us
  int generate = 0;  // --generate N: the hard-class worst-case table instead of the sequences
  double time_cap_us = -1.0;  // --time-cap-us X: override the solver's default cap (0 = off)
  int seed_chunk = 0;         // --seed-chunk S: the generators' seeds of chunk S (--generate)
  std::string only_class;     // --class NAME: one generated class only (--generate)
  int slowest_k = 0;          // --slowest K: list each class's K slowest QPs (--generate)
  int only_index = -1;        // --index I: QP #I of each class only (--generate)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("lvi_qp_bench [--out FILE.json] [--repeats N] [--frame NAME] [--only SEQ] [--ingredients] [--no-peers]\n"
                  "             [--generate N [--seed-chunk S] [--class NAME] [--slowest K] [--index I]] [--time-cap-us X]\n"
                  "             [--solver-clock]\n"
                  "  --no-peers: skip qpOASES/ProxQP even when compiled in (e.g. for --ingredients)\n"
                  "  --generate N: N generated QPs of each hard class (n <= 10, m <= 6), LVI only;\n"
                  "               each QP's time is the fastest of 3 cold solves, and each class's\n"
                  "               slowest 1 %% (>= 20) are re-timed (fastest of 30: 'max re-timed')\n"
                  "  --seed-chunk S: seeds of chunk S (default 0); chunks are disjoint QP streams\n"
                  "  --class NAME: only that generated class (e.g. semidefinite, ill_conditioned)\n"
                  "  --slowest K: list each class's K slowest QPs on stderr (index, n, m, r, status,\n"
                  "               phase, iterations, KKT solves, proximal steps, time cap)\n"
                  "  --index I: only QP #I of each class (I < N; the stream up to it is generated,\n"
                  "               not solved): its status, and its time re-timed (fastest of 30)\n"
                  "  --time-cap-us X: the LVI solver's time cap (default: its default, 200; 0 = off)\n"
                  "  --solver-clock: the sequences' LVI solves also time themselves (Info::solve_us,\n"
                  "               two clock reads per solve, as in the controller); default off: the\n"
                  "               bench times every call itself, peers included\n");
      return 0;
    } else if (a == "--time-cap-us" && i + 1 < argc) {
      time_cap_us = std::atof(argv[++i]);
    } else if (a == "--generate" && i + 1 < argc) {
      generate = std::atoi(argv[++i]);
      if (generate < 1) {
        std::fprintf(stderr, "lvi_qp_bench: --generate expects a count >= 1, got '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--seed-chunk" && i + 1 < argc) {
      seed_chunk = std::atoi(argv[++i]);
      if (seed_chunk < 0) {
        std::fprintf(stderr, "lvi_qp_bench: --seed-chunk expects an integer >= 0, got '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--class" && i + 1 < argc) {
      only_class = argv[++i];
    } else if (a == "--slowest" && i + 1 < argc) {
      slowest_k = std::atoi(argv[++i]);
      if (slowest_k < 1) {
        std::fprintf(stderr, "lvi_qp_bench: --slowest expects a count >= 1, got '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--index" && i + 1 < argc) {
      only_index = std::atoi(argv[++i]);
      if (only_index < 0 || std::to_string(only_index) != argv[i]) {
        std::fprintf(stderr, "lvi_qp_bench: --index expects an integer >= 0, got '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--frame" && i + 1 < argc) {
      frame_name = argv[++i];
    } else if (a == "--only" && i + 1 < argc) {
      only = argv[++i];
    } else if (a == "--ingredients") {
      ingredients = true;
    } else if (a == "--no-peers") {
      peers = false;
    } else if (a == "--solver-clock") {
      solver_clock = true;
    } else {
      std::fprintf(stderr, "lvi_qp_bench: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  try {
    if (only_index >= generate && generate > 0) {
      std::fprintf(stderr, "lvi_qp_bench: --index %d is not below --generate %d\n", only_index, generate);
      return 2;
    }
    if (generate > 0) {
      nlohmann::json report;
      report["generate"] = RunGenerated(generate, time_cap_us, seed_chunk, only_class, slowest_k, only_index);
      std::ofstream(out) << report.dump(2) << "\n";
      std::printf("wrote %s\n", out.c_str());
      return 0;
    }
    const auto model = lvi::model::LoadUrdfFile(LVI_DEFAULT_URDF);
    const int frame = model.FrameId(frame_name);
    nlohmann::json report;
    report["frame"] = frame_name;
    report["repeats"] = repeats;
    report["peers"] = peers;
    for (const char* name : {"mtn", "iwt", "man", "mke", "mvn"}) {
      for (bool tight : {false, true}) {
        const std::string seq_name = std::string(name) + (tight ? "_tight" : "");
        if (!only.empty() && only != seq_name) continue;
        const Sequence seq = Record(model, frame, lvi::qp::ParseScheme(name), tight);
        nlohmann::json j;
        j["ticks"] = seq.qps.size();
        j["ticks_with_active_bounds"] = seq.ticks_with_active_bounds;
        j["active_set_changes"] = seq.active_set_changes;
        j["infeasible_ticks"] = seq.infeasible;
        lvi::qp::Settings lvi_settings;
        if (time_cap_us >= 0.0) lvi_settings.time_cap_us = time_cap_us;
        // As the controller: a joint past its limit (an inverted box on a _tight sequence) is
        // fixed at the midpoint and the tick is infeasible, not invalid input.
        lvi_settings.inverted_limits_invalid = false;
        lvi_settings.measure_solve_time = solver_clock;
        const Stats ours = RunOurs(seq, repeats, lvi_settings);
        j["lvi"] = ToJson(ours);
        j["lvi"]["max_iterations_per_tick"] = ours.max_iterations_per_tick;
        j["lvi"]["ticks_not_solved"] = ours.not_solved;
        j["lvi"]["ticks_by_phase"] = {ours.phase_ticks[0], ours.phase_ticks[1], ours.phase_ticks[2]};
        std::printf("%-10s active %5d changes %4d infeasible %4d | lvi med %.2f p99 %.2f max %.1f us "
                    "rel %.1e it/tick max %d not_solved %d phases %d/%d/%d",
                    seq.name.c_str(), seq.ticks_with_active_bounds, seq.active_set_changes,
                    seq.infeasible, ours.median, ours.p99, ours.max, ours.worst_residual,
                    ours.max_iterations_per_tick, ours.not_solved, ours.phase_ticks[0],
                    ours.phase_ticks[1], ours.phase_ticks[2]);
        std::vector<char> feasible;
        {
          lvi::qp::LviSolver probe(6, 3);
          for (const auto& qp : seq.qps)
            feasible.push_back(probe.Solve(qp).status != lvi::qp::Status::kInfeasible);
        }
#ifdef LVI_HAVE_QPOASES
        if (peers) {
          for (const char* variant : {"default", "mpc", "reliable"}) {
            const Stats qpo = RunQpOases(seq, repeats, variant, feasible);
            const std::string key = std::string("qpoases_") + variant;
            j[key] = ToJson(qpo);
            j["ratio_median_vs_" + key] = ours.median / qpo.median;
            j["ratio_p99_vs_" + key] = ours.p99 / qpo.p99;
            std::printf(" | qpOASES-%s med %.2f p99 %.2f (x%.2f) rel %.1e fail %d", variant,
                        qpo.median, qpo.p99, ours.median / qpo.median, qpo.worst_residual,
                        qpo.failures);
          }
        }
#endif
#ifdef LVI_HAVE_PROXSUITE
        if (peers) {
          const Stats prox = RunProxQp(seq, repeats, feasible);
          j["proxqp_box"] = ToJson(prox);
          j["ratio_median_vs_proxqp_box"] = ours.median / prox.median;
          j["ratio_p99_vs_proxqp_box"] = ours.p99 / prox.p99;
          std::printf(" | ProxQP-box med %.2f p99 %.2f (x%.2f) rel %.1e fail %d", prox.median,
                      prox.p99, ours.median / prox.median, prox.worst_residual, prox.failures);
        }
#endif
        std::printf("\n");
        std::fflush(stdout);
        if (ingredients) {
          // Iteration counts of each ingredient (docs/SOLVER.md), capped at 200000 per tick.
          nlohmann::json ing;
          struct V { const char* name; bool scale, warm, active; };
          // (The projection-only variants went with LviSolver's second copy of the paper's
          // iteration; ProjectionSolver's figures are lvi_pc_bench's.)
          for (const V v : {V{"scaling_warm_active_set", true, true, true},
                            V{"active_set_cold", true, false, true}}) {
            lvi::qp::Settings s;
            s.scaling = v.scale;
            s.warm_start = v.warm;
            (void)v.active;
            s.max_iterations = 200000;
            s.time_cap_us = 0.0;  // iteration counts, not a real-time solve
            lvi::qp::LviSolver solver(6, 3, s);
            std::vector<int> it;
            int unsolved = 0;
            // Every 100th tick (the projection variants are slow), in order.
            for (size_t k = 0; k < seq.qps.size(); k += v.warm ? 1 : 100) {
              const auto& info = solver.Solve(seq.qps[k]);
              if (v.warm && k % 100 != 0) continue;
              it.push_back(info.iterations);
              unsolved += info.status != lvi::qp::Status::kSolved;
            }
            std::sort(it.begin(), it.end());
            ing[v.name] = {{"median_iterations", it[it.size() / 2]},
                           {"max_iterations", it.back()}, {"not_solved", unsolved},
                           {"samples", it.size()}};
            std::printf("    %-24s median %7d max %7d iterations, not solved %d/%zu\n", v.name,
                        it[it.size() / 2], it.back(), unsolved, it.size());
            std::fflush(stdout);
          }
          j["ingredients"] = ing;
        }
        report["sequences"][seq.name] = j;
      }
    }
    std::ofstream(out) << report.dump(2) << "\n";
    std::printf("wrote %s\n", out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lvi_qp_bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
