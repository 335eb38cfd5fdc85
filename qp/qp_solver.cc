#include "qp/qp_solver.h"

#include <algorithm>

namespace lvi::qp {

PcSettings MakePcSettings(const Settings& s) {
  PcSettings p;
  p.tolerance = s.tolerance;
  p.inaccurate_tolerance = s.inaccurate_tolerance;
  p.max_iterations = s.max_iterations;
  p.warm_start = s.warm_start;
  p.scaling = s.scaling;
  return p;
}

NetworkSettings MakeNetworkSettings(const Settings& s) {
  NetworkSettings p;
  p.gamma = s.gamma;
  p.dt_s = s.network_dt_s;
  p.min_substeps = s.network_substeps;
  p.max_substeps = std::max(s.network_max_substeps, s.network_substeps);
  p.tolerance = s.tolerance;
  p.inaccurate_tolerance = s.inaccurate_tolerance;
  p.settle_time_s = s.network_settle_time_s;
  p.scaling = s.network_scaling;
  return p;
}

QpSolver::QpSolver(int n, int m, const Settings& settings) : QpSolver(n, m, 0, settings) {}

QpSolver::QpSolver(int n, int m, int r, const Settings& settings)
    : settings_(settings), solver_(MakeSolver(n, m, r, settings)) {}

}  // namespace lvi::qp
