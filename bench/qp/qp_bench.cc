// PUMA560 straight-line task (docs: /work/shared/puma560.md) integrated in process at 1 kHz
// for 10 s with each scheme, recording every tick's QP; then each sequence is solved tick by
// tick, warm-started, by the LVI solver and the peers, all to KKT residual <= 1e-9, and the
// per-solve times are summarised (median, p99, max) as text and JSON.
//
// lvi_qp_bench [--out FILE.json] [--repeats N] [--frame tool0|wrist_center]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "controller/model/arm_model.h"
#include "controller/qp/lvi_solver.h"
#include "controller/qp/schemes.h"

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

// Independent LVI residual (eq. 29) of (x, y).
double Residual(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  double r = 0.0;
  for (int k = 0; k < qp.m(); ++k) r = std::max(r, std::abs(qp.J.row(k).dot(x) - qp.d[k]));
  const Eigen::VectorXd g = qp.W * x + qp.b - qp.J.transpose() * y;
  for (int i = 0; i < qp.n(); ++i)
    r = std::max(r, std::abs(x[i] - std::clamp(x[i] - g[i], qp.xi_lower[i], qp.xi_upper[i])));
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
  double median = 0, p99 = 0, max = 0, worst_residual = 0;
  long iterations = 0;
  int failures = 0;
  int max_iterations_per_tick = 0;  // LVI only: the largest Info.iterations of one solve
  int not_solved = 0;               // LVI only: ticks with a status other than solved/infeasible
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
    lvi::qp::LviSolver solver(6, 3, settings);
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
        const double res = Residual(qp, solver.x(), solver.y());
        if (info.status != lvi::qp::Status::kInfeasible) {
          agg.worst_residual = std::max(agg.worst_residual, res);
          agg.failures += res > 1e-9;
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
  return s;
}

#ifdef LVI_HAVE_QPOASES
Stats RunQpOases(const Sequence& seq, int repeats) {
  using namespace qpOASES;
  std::vector<double> times;
  Stats agg;
  const int n = 6, m = 3;
  for (int r = 0; r < repeats; ++r) {
    SQProblem solver(n, m);
    Options opt;
    opt.setToReliable();
    opt.printLevel = PL_NONE;
    opt.terminationTolerance = 1e-12;
    solver.setOptions(opt);
    bool first = true;
    real_t H[36], g[6], A[18], lb[6], ub[6], lbA[3], ubA[3], x[6], dual[9];
    for (const auto& qp : seq.qps) {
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
      const returnValue rv = first ? solver.init(H, g, A, lb, ub, lbA, ubA, nwsr)
                                   : solver.hotstart(H, g, A, lb, ub, lbA, ubA, nwsr);
      solver.getPrimalSolution(x);
      const auto t1 = Clock::now();
      first = false;
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0) {
        solver.getDualSolution(dual);
        Eigen::VectorXd ex(n), ey(m);
        for (int i = 0; i < n; ++i) ex[i] = x[i];
        for (int k = 0; k < m; ++k) ey[k] = dual[n + k];  // H x + g = A' yA + yB
        const double res = Residual(qp, ex, ey);
        agg.worst_residual = std::max(agg.worst_residual, res);
        agg.failures += (rv != SUCCESSFUL_RETURN) || res > 1e-9;
        agg.iterations += nwsr;
      }
    }
  }
  Stats s = Summarise(times);
  s.iterations = agg.iterations;
  s.worst_residual = agg.worst_residual;
  s.failures = agg.failures;
  return s;
}
#endif

#ifdef LVI_HAVE_PROXSUITE
Stats RunProxQp(const Sequence& seq, int repeats) {
  namespace pq = proxsuite::proxqp;
  std::vector<double> times;
  Stats agg;
  const int n = 6, m = 3;
  for (int r = 0; r < repeats; ++r) {
    pq::dense::QP<double> solver(n, m, n);
    solver.settings.eps_abs = 1e-9;
    solver.settings.max_iter = 200;  // bounded: at 1e-9 it often runs to the cap
    solver.settings.eps_rel = 0.0;
    solver.settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    solver.settings.verbose = false;
    const Eigen::MatrixXd C = Eigen::MatrixXd::Identity(n, n);
    bool first = true;
    for (const auto& qp : seq.qps) {
      const auto t0 = Clock::now();
      if (first) {
        solver.init(qp.W, qp.b, qp.J, qp.d, C, qp.xi_lower, qp.xi_upper);
      } else {
        solver.update(qp.W, qp.b, qp.J, qp.d, C, qp.xi_lower, qp.xi_upper);
      }
      solver.solve();
      const auto t1 = Clock::now();
      first = false;
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == 0) {
        // ProxQP: H x + g + A' y + C' z = 0, so our y (W x + b - J' y = nu) is -y.
        const Eigen::VectorXd ey = -solver.results.y;
        const double res = Residual(qp, solver.results.x, ey);
        agg.worst_residual = std::max(agg.worst_residual, res);
        agg.failures += res > 1e-9;
        agg.iterations += solver.results.info.iter;
      }
    }
  }
  Stats s = Summarise(times);
  s.iterations = agg.iterations;
  s.worst_residual = agg.worst_residual;
  s.failures = agg.failures;
  return s;
}
#endif

nlohmann::json ToJson(const Stats& s) {
  return {{"median_us", s.median},         {"p99_us", s.p99},
          {"max_us", s.max},               {"iterations_total", s.iterations},
          {"worst_kkt_residual", s.worst_residual}, {"ticks_above_1e-9", s.failures}};
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "qp_bench.json", frame_name = "tool0";
  int repeats = 3;
  bool ingredients = false;
  bool peers = true;
  std::string only;  // run just this sequence (e.g. "mtn" or "mke_tight")
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("lvi_qp_bench [--out FILE.json] [--repeats N] [--frame NAME] [--only SEQ] [--ingredients] [--no-peers]\n"
                  "  --no-peers: skip qpOASES/ProxQP even when compiled in (e.g. for --ingredients)\n");
      return 0;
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
    } else {
      std::fprintf(stderr, "lvi_qp_bench: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  try {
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
        const Stats ours = RunOurs(seq, repeats, lvi::qp::Settings());
        j["lvi"] = ToJson(ours);
        j["lvi"]["max_iterations_per_tick"] = ours.max_iterations_per_tick;
        j["lvi"]["ticks_not_solved"] = ours.not_solved;
        std::printf("%-10s active %5d changes %4d infeasible %4d | lvi med %.2f p99 %.2f max %.1f us "
                    "res %.1e it/tick max %d not_solved %d",
                    seq.name.c_str(), seq.ticks_with_active_bounds, seq.active_set_changes,
                    seq.infeasible, ours.median, ours.p99, ours.max, ours.worst_residual,
                    ours.max_iterations_per_tick, ours.not_solved);
#ifdef LVI_HAVE_QPOASES
        if (peers) {
        const Stats qpo = RunQpOases(seq, repeats);
        j["qpoases"] = ToJson(qpo);
        j["ratio_median_vs_qpoases"] = ours.median / qpo.median;
        std::printf(" | qpOASES med %.2f p99 %.2f (x%.2f) res %.1e", qpo.median, qpo.p99,
                    ours.median / qpo.median, qpo.worst_residual);
        }
#endif
#ifdef LVI_HAVE_PROXSUITE
        if (peers) {
        const Stats prox = RunProxQp(seq, repeats);
        j["proxqp"] = ToJson(prox);
        j["ratio_median_vs_proxqp"] = ours.median / prox.median;
        std::printf(" | ProxQP med %.2f p99 %.2f (x%.2f) res %.1e", prox.median, prox.p99,
                    ours.median / prox.median, prox.worst_residual);
        }
#endif
        std::printf("\n");
        std::fflush(stdout);
        if (ingredients) {
          // Iteration counts of each ingredient (docs/SOLVER.md), capped at 200000 per tick.
          nlohmann::json ing;
          struct V { const char* name; bool scale, warm, active; };
          for (const V v : {V{"plain_94lvi", false, false, false}, V{"scaling", true, false, false},
                            V{"scaling_warm", true, true, false},
                            V{"scaling_warm_active_set", true, true, true},
                            V{"active_set_cold", true, false, true}}) {
            lvi::qp::Settings s;
            s.scaling = v.scale;
            s.warm_start = v.warm;
            s.active_set = v.active;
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
