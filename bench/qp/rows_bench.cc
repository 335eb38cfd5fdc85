// lvi_rows_bench: a Panda-sized QP with inequality rows, solved as a warm-started sequence by
// the library's default solver, ActiveSetSolver (input gate, LviSolver: the last tick's active
// rows as equalities, else the rows lifted, row_lift.h; the certificate on every answer), and, when compiled in
// (setup_peers.sh), by qpOASES (SQProblem hot start) on the same sequence in the same run.
//
//   n = 7 variables, m = 6 equality rows (a 6-D task), 14 box bounds, r inequality rows (default
//   10: 7 torque-like rows  lo <= H x <= hi  around H x0 and 3 one-sided distance-like rows
//   n_k' J x >= c_k). The sequence (default 2000 ticks) moves smoothly: W = H(t)^2-like SPD,
//   J(t), d(t) = J x0(t) with x0(t) inside the box and the rows, and the row bounds set so that
//   rows become active and inactive along it (the JSON counts the ticks with active rows).
// Output: one JSON object (stdout or --out FILE): per solver median / p99 / max us per solve,
// ratios to qpOASES from the same run, status counts, the worst row violation.
// Timing is wall time around each Solve (lvi::clock::MonotonicNs), repeated --repeats times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/cli/run_main.h"
#include "common/clock/clock.h"
#include "qp/active_set_solver.h"
#include "qp/qp_problem.h"

#ifdef LVI_HAVE_QPOASES
#include <qpOASES.hpp>
#endif

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kN = 7, kM = 6;

std::vector<lvi::qp::QpProblem> MakeSequence(int ticks, int r, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a0(kN, kN), a1(kN, kN), j0(kM, kN), j1(kM, kN), rows0(3, kN), rows1(3, kN);
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) {
      a0(i, j) = u(rng);
      a1(i, j) = 0.3 * u(rng);
    }
  for (int k = 0; k < kM; ++k)
    for (int j = 0; j < kN; ++j) {
      j0(k, j) = u(rng);
      j1(k, j) = 0.2 * u(rng);
    }
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < kN; ++j) {
      rows0(k, j) = u(rng);
      rows1(k, j) = 0.2 * u(rng);
    }
  Eigen::VectorXd phase(kN), bias(kN);
  for (int i = 0; i < kN; ++i) {
    phase[i] = 3.0 * u(rng);
    bias[i] = 2.0 * u(rng);
  }
  std::vector<lvi::qp::QpProblem> seq;
  seq.reserve(ticks);
  for (int t = 0; t < ticks; ++t) {
    const double s = 1e-3 * t;  // 1 kHz, 2 s by default
    const Eigen::MatrixXd a = a0 + std::sin(1.3 * s) * a1;
    const Eigen::MatrixXd h = a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(kN, kN);
    lvi::qp::QpProblem qp(kN, kM, r);
    qp.W = h * h;  // MTN-like: W = H^2, b = H (c + g)
    Eigen::VectorXd cg(kN), x0(kN);
    for (int i = 0; i < kN; ++i) {
      cg[i] = bias[i] + std::sin(2.0 * s + phase[i]);
      x0[i] = 0.8 * std::sin(1.7 * s + phase[i]);
      qp.xi_lower[i] = -2.0;
      qp.xi_upper[i] = 2.0;
    }
    qp.b = h * cg;
    qp.J = j0 + std::sin(0.9 * s) * j1;
    qp.d = qp.J * x0;
    // Rows through x0 with a slack that opens and closes along the sequence: the optimum
    // (which wants H x = -(c + g)) presses against some of them part of the time.
    const Eigen::VectorXd hx0 = h * x0;
    for (int k = 0; k < std::min(r, kN); ++k) {
      qp.A.row(k) = h.row(k);
      const double slack = 0.2 + 1.5 * (1.0 + std::sin(3.0 * s + phase[k]));
      qp.a_lower[k] = hx0[k] - slack;
      qp.a_upper[k] = hx0[k] + slack;
    }
    for (int k = kN; k < r; ++k) {
      const Eigen::RowVectorXd row = rows0.row(k - kN) + std::sin(1.1 * s) * rows1.row(k - kN);
      qp.A.row(k) = row;
      qp.a_lower[k] = row.dot(x0) - 0.1 - 0.5 * (1.0 + std::cos(2.5 * s + phase[k - kN]));
      qp.a_upper[k] = kInf;
    }
    seq.push_back(qp);
  }
  return seq;
}

struct Stats {
  double median = 0.0, p99 = 0.0, max = 0.0;
  int not_solved = 0, ticks_with_active_rows = 0;
  int kkt_solves = 0, phase_past_zero = 0;  // over the first pass (LVI only)
  double worst_row_violation = 0.0;
};

Stats Summarise(std::vector<double>& t) {
  Stats s;
  std::sort(t.begin(), t.end());
  s.median = t[t.size() / 2];
  s.p99 = t[std::min(t.size() - 1, static_cast<size_t>(0.99 * t.size()))];
  s.max = t.back();
  return s;
}

double UsSince(int64_t t0) { return 1e-3 * static_cast<double>(lvi::clock::MonotonicNs() - t0); }

// dump: when open, every answer of the first pass (x, y, lambda, status) as exact hex floats,
// one line per tick, so that two builds' answers can be compared with cmp.
Stats RunLvi(const std::vector<lvi::qp::QpProblem>& seq, int r, int repeats, bool warm,
             std::FILE* dump) {
  std::vector<double> times;
  int not_solved = 0, active = 0, kkt = 0, past_zero = 0;
  double viol = 0.0;
  lvi::qp::Settings s;
  s.warm_start = warm;
  for (int rep = 0; rep < repeats; ++rep) {
    lvi::qp::ActiveSetSolver solver(kN, kM, r, s);  // the library's default (certified) solver
    for (const auto& qp : seq) {
      const int64_t t0 = lvi::clock::MonotonicNs();
      const lvi::qp::Info& info = solver.Solve(qp);
      times.push_back(UsSince(t0));
      if (rep == 0 && dump != nullptr) {
        std::fprintf(dump, "%d", static_cast<int>(info.status));
        for (const Eigen::VectorXd* v : {&solver.x(), &solver.y(), &solver.lambda()})
          for (Eigen::Index i = 0; i < v->size(); ++i) std::fprintf(dump, " %a", (*v)[i]);
        std::fprintf(dump, "\n");
      }
      if (rep == 0) {
        not_solved += info.status != lvi::qp::Status::kSolved;
        active += info.active_rows > 0;
        kkt += info.kkt_solves;
        past_zero += info.phase > 0;
        viol = std::max(viol, info.row_violation);
      }
    }
  }
  Stats st = Summarise(times);
  st.not_solved = not_solved;
  st.ticks_with_active_rows = active;
  st.kkt_solves = kkt;
  st.phase_past_zero = past_zero;
  st.worst_row_violation = viol;
  return st;
}

#ifdef LVI_HAVE_QPOASES
Stats RunQpOases(const std::vector<lvi::qp::QpProblem>& seq, int r, int repeats, bool mpc) {
  using namespace qpOASES;
  std::vector<double> times;
  int not_solved = 0;
  double viol = 0.0;
  const int nc = kM + r;
  std::vector<real_t> H(kN * kN), g(kN), A(nc * kN), lb(kN), ub(kN), lbA(nc), ubA(nc), x(kN);
  auto fin = [](double v) { return std::isinf(v) ? (v > 0 ? INFTY : -INFTY) : v; };
  for (int rep = 0; rep < repeats; ++rep) {
    SQProblem solver(kN, nc);
    Options opt;
    if (mpc) opt.setToMPC();
    opt.printLevel = PL_NONE;
    solver.setOptions(opt);
    bool first = true;
    for (const auto& qp : seq) {
      for (int i = 0; i < kN; ++i) {
        for (int j = 0; j < kN; ++j) H[i * kN + j] = qp.W(i, j);
        g[i] = qp.b[i];
        lb[i] = qp.xi_lower[i];
        ub[i] = qp.xi_upper[i];
      }
      for (int k = 0; k < kM; ++k) {
        for (int j = 0; j < kN; ++j) A[k * kN + j] = qp.J(k, j);
        lbA[k] = ubA[k] = qp.d[k];
      }
      for (int k = 0; k < r; ++k) {
        for (int j = 0; j < kN; ++j) A[(kM + k) * kN + j] = qp.A(k, j);
        lbA[kM + k] = fin(qp.a_lower[k]);
        ubA[kM + k] = fin(qp.a_upper[k]);
      }
      int_t nwsr = 200;
      const int64_t t0 = lvi::clock::MonotonicNs();
      const returnValue rv =
          first ? solver.init(H.data(), g.data(), A.data(), lb.data(), ub.data(), lbA.data(),
                              ubA.data(), nwsr)
                : solver.hotstart(H.data(), g.data(), A.data(), lb.data(), ub.data(), lbA.data(),
                                  ubA.data(), nwsr);
      if (rv != SUCCESSFUL_RETURN) {
        solver.reset();
        first = true;
      } else {
        first = false;
      }
      solver.getPrimalSolution(x.data());
      times.push_back(UsSince(t0));
      if (rep == 0) {
        not_solved += rv != SUCCESSFUL_RETURN;
        Eigen::VectorXd ex = Eigen::Map<const Eigen::VectorXd>(x.data(), kN);
        viol = std::max(viol, lvi::qp::RowViolation(qp, ex));
      }
    }
  }
  Stats st = Summarise(times);
  st.not_solved = not_solved;
  st.worst_row_violation = viol;
  return st;
}
#endif

nlohmann::json ToJson(const Stats& s) {
  return {{"median_us", s.median}, {"p99_us", s.p99}, {"max_us", s.max},
          {"not_solved", s.not_solved}, {"ticks_with_active_rows", s.ticks_with_active_rows},
          {"kkt_solves", s.kkt_solves}, {"ticks_past_phase_zero", s.phase_past_zero},
          {"worst_row_violation", s.worst_row_violation}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Panda-sized QP (n = 7, m = 6, 14 box bounds, r inequality rows), warm-started "
               "sequence: LVI solver vs qpOASES in the same run; JSON on stdout or --out.",
               "lvi_rows_bench"};
  int ticks = 2000, rows = 10, repeats = 5;
  unsigned seed = 1;
  std::string out;
  std::string dump;
  bool no_cold = false, no_peers = false;
  app.add_option("--ticks", ticks, "QPs in the sequence")->check(CLI::Range(10, 1000000));
  app.add_option("--rows", rows, "inequality rows r (0..10)")->check(CLI::Range(0, 10));
  app.add_option("--repeats", repeats, "passes over the sequence")->check(CLI::Range(1, 1000));
  app.add_option("--seed", seed, "sequence seed");
  app.add_option("--out", out, "write the JSON here instead of stdout");
  app.add_option("--dump", dump,
                 "write every warm answer of the first pass (status, x, y, lambda as %a hex) here");
  app.add_flag("--no-cold", no_cold,
               "skip the cold (warm_start = false) LVI run (e.g. to profile the warm path)");
  app.add_flag("--no-peers", no_peers, "skip qpOASES even when compiled in (no ratios then)");
  return lvi::cli::RunMain(app, argc, argv, [&] {
    const auto seq = MakeSequence(ticks, rows, seed);
    nlohmann::json report;
    report["n"] = kN;
    report["m"] = kM;
    report["r"] = rows;
    report["ticks"] = ticks;
    report["repeats"] = repeats;
    std::FILE* dump_file = nullptr;
    if (!dump.empty() && (dump_file = std::fopen(dump.c_str(), "w")) == nullptr)
      throw std::runtime_error("cannot write '" + dump + "'");
    const Stats warm = RunLvi(seq, rows, repeats, true, dump_file);
    if (dump_file != nullptr) std::fclose(dump_file);
    report["lvi_discrete_warm"] = ToJson(warm);
    if (!no_cold) report["lvi_discrete_cold"] = ToJson(RunLvi(seq, rows, repeats, false, nullptr));
#ifdef LVI_HAVE_QPOASES
    if (no_peers) {
      report["qpoases"] = "skipped (--no-peers)";
    } else {
      const Stats qd = RunQpOases(seq, rows, repeats, false);
      const Stats qm = RunQpOases(seq, rows, repeats, true);
      report["qpoases_default"] = ToJson(qd);
      report["qpoases_mpc"] = ToJson(qm);
      report["ratio_median_vs_qpoases_default"] = warm.median / qd.median;
      report["ratio_p99_vs_qpoases_default"] = warm.p99 / qd.p99;
      report["ratio_median_vs_qpoases_mpc"] = warm.median / qm.median;
      report["ratio_p99_vs_qpoases_mpc"] = warm.p99 / qm.p99;
    }
#else
    report["qpoases"] = "not compiled in (bench/qp/setup_peers.sh)";
#endif
    const std::string text = report.dump(2);
    if (out.empty()) {
      std::cout << text << "\n";
    } else {
      std::ofstream f(out);
      if (!f) throw std::runtime_error("cannot write '" + out + "'");
      f << text << "\n";
    }
    return 0;
  });
}
