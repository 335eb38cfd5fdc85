// lvictl.QpSolver, lvictl.QpResult, lvictl.solve_qp, and Scenario.solver_method: the ONLY file of
// the module that touches the QP solver's API (qp/qp_solver.h: qp::QpSolver, qp::Settings,
// qp::Method, qp::Info, qp::Status: qp/status.h). The Python names of the methods are the
// library's: "active_set", "projection" and "network".
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include "bindings.h"
#include "bind_qp.h"
#include "controller/control/scenario.h"
#include "convert.h"
#include "qp/qp_problem.h"
#include "qp/qp_solver.h"
#include "qp/status.h"

namespace lvi::python {

namespace {

using OptArray = std::optional<InArray>;
constexpr double kInf = std::numeric_limits<double>::infinity();

qp::Method ParseMethod(const std::string& name) {
  qp::Method m{};
  const char* error = nullptr;
  if (!qp::ParseMethod(name.c_str(), &m, &error)) {
    throw std::invalid_argument("method: unknown \"" + name + "\" (" + error + ")");
  }
  return m;
}

const char* MethodName(qp::Method method) { return qp::ToString(method); }

// The keyword settings QpSolver takes (qp::Settings' fields of the same names).
void ApplySetting(qp::Settings& s, const std::string& key, nb::handle value) {
  auto real = [&](double& field) {
    const double v = nb::cast<double>(value);
    if (!std::isfinite(v) || v < 0.0) throw std::invalid_argument(key + ": expected a finite number >= 0");
    field = v;
  };
  auto count = [&](int& field) {
    const int v = nb::cast<int>(value);
    if (v < 1) throw std::invalid_argument(key + ": expected an integer >= 1");
    field = v;
  };
  if (key == "tolerance") return real(s.tolerance);
  if (key == "tolerance_rel") return real(s.tolerance_rel);
  if (key == "inaccurate_tolerance") return real(s.inaccurate_tolerance);
  if (key == "time_cap_us") return real(s.time_cap_us);
  if (key == "gamma") return real(s.gamma);
  if (key == "network_dt_s") return real(s.network_dt_s);
  if (key == "rank_tolerance") return real(s.rank_tolerance);
  if (key == "max_iterations") return count(s.max_iterations);
  if (key == "network_substeps") return count(s.network_substeps);
  if (key == "network_max_substeps") return count(s.network_max_substeps);
  if (key == "active_set_steps") return count(s.active_set_steps);
  if (key == "warm_start") { s.warm_start = nb::cast<bool>(value); return; }
  if (key == "scaling") { s.scaling = nb::cast<bool>(value); return; }
  throw std::invalid_argument("unknown setting \"" + key +
                              "\" (expected tolerance, tolerance_rel, inaccurate_tolerance, "
                              "max_iterations, time_cap_us, warm_start, scaling, active_set_steps, "
                              "rank_tolerance, gamma, network_dt_s, network_substeps, "
                              "network_max_substeps)");
}

// x is made as a NumPy array by the solve; y and lam are kept as Eigen vectors and made into
// arrays on first access (most callers read x only), then the same array on every access.
struct QpResult {
  nb::object x;
  Eigen::VectorXd y_values, lam_values;
  nb::object y, lam;
  const char* status = "";  // qp::ToString's static strings
  int iterations = 0;
  double solve_us = 0.0;
  double kkt_residual = 0.0;
  double primal_residual = 0.0;
  double dual_residual = 0.0;
};

// The array of a lazily converted result field (made on first access, then kept).
OutArray Lazy(nb::object& slot, const Eigen::VectorXd& values) {
  if (!slot.is_valid()) slot = NewVector(values).obj;
  return OutArray{slot};
}

void CheckFinite(const Eigen::MatrixXd& a, const char* what) {
  for (long i = 0; i < a.rows(); ++i)
    for (long j = 0; j < a.cols(); ++j)
      if (!std::isfinite(a(i, j)))
        throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "][" +
                                    std::to_string(j) + "] is not finite");
}
void CheckFinite(const Eigen::VectorXd& v, const char* what) {
  for (long i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] is not finite");
}
// Bounds: +-inf for no bound, never NaN, never a lower +inf or an upper -inf.
void CheckBounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const char* lo_name,
                 const char* hi_name) {
  for (long i = 0; i < lo.size(); ++i) {
    if (std::isnan(lo[i]) || lo[i] == kInf)
      throw std::invalid_argument(std::string(lo_name) + "[" + std::to_string(i) + "] is " +
                                  (std::isnan(lo[i]) ? "nan" : "+inf"));
    if (std::isnan(hi[i]) || hi[i] == -kInf)
      throw std::invalid_argument(std::string(hi_name) + "[" + std::to_string(i) + "] is " +
                                  (std::isnan(hi[i]) ? "nan" : "-inf"));
  }
}

// A solver sized once (n, m, r) and reused: warm starts carry over between solve() calls.
class PyQpSolver {
 public:
  PyQpSolver(int n, int m, int r, const std::string& method, const nb::kwargs& kwargs)
      : settings_(MakeSettings(method, kwargs)),
        solver_(Checked(n, m, r), m, r, settings_),
        qp_(n, m, r),
        llt_(n),
        eig_(n) {}

  QpResult Solve(const InArray& W, const InArray& b, const InArray& J, const InArray& d,
                 const InArray& lower, const InArray& upper, const OptArray& A,
                 const OptArray& a_lower, const OptArray& a_upper) {
    const long n = qp_.n(), m = qp_.m(), r = qp_.r();
    ToMatrix(W, n, n, "W", qp_.W);
    ToVector(b, n, "b", qp_.b);
    ToMatrix(J, m, n, "J", qp_.J);
    ToVector(d, m, "d", qp_.d);
    ToVector(lower, n, "lower", qp_.xi_lower);
    ToVector(upper, n, "upper", qp_.xi_upper);
    const int given = A.has_value() + a_lower.has_value() + a_upper.has_value();
    if (given != 0 && given != 3)
      throw std::invalid_argument("inequality rows need all of A, a_lower, a_upper");
    if (given == 0 && r > 0)
      throw std::invalid_argument("A: this solver was made for " + std::to_string(r) +
                                  " inequality rows; pass A, a_lower, a_upper");
    if (given == 3) {
      ToMatrix(*A, r, n, "A", qp_.A);
      ToVector(*a_lower, r, "a_lower", qp_.a_lower);
      ToVector(*a_upper, r, "a_upper", qp_.a_upper);
    }
    CheckFinite(qp_.W, "W");
    CheckFinite(qp_.b, "b");
    CheckFinite(qp_.J, "J");
    CheckFinite(qp_.d, "d");
    CheckFinite(qp_.A, "A");
    CheckBounds(qp_.xi_lower, qp_.xi_upper, "lower", "upper");
    CheckBounds(qp_.a_lower, qp_.a_upper, "a_lower", "a_upper");
    const double scale = std::max(1.0, qp_.W.cwiseAbs().maxCoeff());
    for (long i = 0; i < n; ++i)
      for (long j = i + 1; j < n; ++j)
        if (std::abs(qp_.W(i, j) - qp_.W(j, i)) > 1e-12 * scale)
          throw std::invalid_argument("W is not symmetric: W[" + std::to_string(i) + "][" +
                                      std::to_string(j) + "] != W[" + std::to_string(j) + "][" +
                                      std::to_string(i) + "]");
    CheckConvex(scale);
    const qp::Info& info = solver_.Solve(qp_);
    QpResult res;
    res.x = NewVector(solver_.x()).obj;
    res.y_values = solver_.y();
    res.lam_values = solver_.lambda();
    res.status = qp::ToString(info.status);
    res.iterations = info.iterations;
    res.solve_us = info.solve_us;
    res.kkt_residual = info.kkt_residual;
    res.primal_residual = info.primal_residual;
    res.dual_residual = info.dual_residual;
    return res;
  }

  void Reset() { solver_.Reset(); }
  int n() const { return qp_.n(); }
  int m() const { return qp_.m(); }
  int r() const { return qp_.r(); }
  std::string method() const { return MethodName(settings_.method); }

 private:
  // Convex: W positive semidefinite, as lvi_qp decides it (smallest eigenvalue not below
  // -1e-12 |W|). A Cholesky factorization that succeeds proves W positive definite, far inside
  // that bound, at a tenth of an eigenvalue solve; only a W it fails on (semidefinite,
  // indefinite) goes to the eigenvalues.
  void CheckConvex(double scale) {
    llt_.compute(qp_.W);
    if (llt_.info() == Eigen::Success) return;
    eig_.compute(qp_.W, Eigen::EigenvaluesOnly);
    if (eig_.info() != Eigen::Success || eig_.eigenvalues()[0] < -1e-12 * scale)
      throw std::invalid_argument("W is not positive semidefinite (smallest eigenvalue " +
                                  std::to_string(eig_.eigenvalues()[0]) + ")");
  }

  static qp::Settings MakeSettings(const std::string& method, const nb::kwargs& kwargs) {
    qp::Settings s;
    s.method = ParseMethod(method);
    for (auto [k, v] : kwargs) ApplySetting(s, nb::cast<std::string>(k), v);
    return s;
  }
  static int Checked(int n, int m, int r) {
    if (n < 1 || m < 0 || r < 0 || n > 10000 || m > 10000 || r > 10000)
      throw std::invalid_argument("QpSolver: expected 1 <= n, 0 <= m, 0 <= r (each <= 10000), got n = " +
                                  std::to_string(n) + ", m = " + std::to_string(m) + ", r = " +
                                  std::to_string(r));
    return n;
  }

  qp::Settings settings_;
  qp::QpSolver solver_;
  qp::QpProblem qp_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_;
};

// solve_qp's solvers, one per (n, m, r, method), made on first use and reset before each solve:
// a cold solve with default settings, as a new solver gives, without building one per call.
// Kept for the life of the process (the module holds the GIL whenever it touches them); at most
// kMaxCached sizes (the oldest is dropped past that).
class SolverCache {
 public:
  PyQpSolver& Get(int n, int m, int r, qp::Method method) {
    for (auto& e : entries_)
      if (e.n == n && e.m == m && e.r == r && e.method == method) return *e.solver;
    auto solver = std::make_unique<PyQpSolver>(n, m, r, MethodName(method), nb::kwargs());
    if (entries_.size() >= kMaxCached) entries_.erase(entries_.begin());
    entries_.push_back({n, m, r, method, std::move(solver)});
    return *entries_.back().solver;
  }

 private:
  static constexpr size_t kMaxCached = 16;
  struct Entry {
    int n, m, r;
    qp::Method method;
    std::unique_ptr<PyQpSolver> solver;
  };
  std::vector<Entry> entries_;
};

SolverCache& Cache() {
  static SolverCache* cache = new SolverCache();  // never destroyed (no teardown order issue at exit)
  return *cache;
}

const char* const kSolveDoc =
    "Solves  min 1/2 x'Wx + b'x  s.t.  J x = d, lower <= x <= upper, a_lower <= A x <= a_upper.\n"
    "W (n, n) symmetric positive semidefinite, b (n,), J (m, n), d (m,), lower/upper (n,) with -inf/+inf "
    "for no bound; A (r, n), a_lower/a_upper (r,) optional (all three or none). float64 arrays "
    "(other dtypes converted). Returns a QpResult: x, y (task multipliers), lam (row multipliers), "
    "status (\"solved\", \"inaccurate\", \"infeasible\", \"unbounded\", \"max_iterations\", "
    "\"invalid_input\": lvi_qp's strings), iterations, solve_us. ValueError for a wrong shape, NaN/Inf, W not symmetric or not "
    "positive semidefinite.";
const char* const kSolveQpDoc =
    "One cold solve with default settings (as lvi_qp) of the QP described in QpSolver.solve: "
    "solve_qp(W, b, J, d, lower, upper, A=None, a_lower=None, a_upper=None, method=\"active_set\").";

}  // namespace

std::string ScenarioSolverMethod(const control::Scenario& s) { return MethodName(s.solver.method); }
void SetScenarioSolverMethod(control::Scenario& s, const std::string& method) {
  s.solver.method = ParseMethod(method);
}

void BindQp(nb::module_& m) {
  nb::class_<QpResult>(m, "QpResult", "The answer of solve_qp / QpSolver.solve.")
      .def_prop_ro("x", [](const QpResult& r) { return OutArray{r.x}; }, "Solution (n,) float64.")
      .def_prop_ro("y", [](QpResult& r) { return Lazy(r.y, r.y_values); }, "Multipliers of J x = d (m,).")
      .def_prop_ro("lam", [](QpResult& r) { return Lazy(r.lam, r.lam_values); },
                   "Multipliers of the inequality rows (r,); empty without rows.")
      .def_prop_ro("status", [](const QpResult& r) { return r.status; }, "\"solved\", \"inaccurate\", "
                   "\"infeasible\", \"max_iterations\" or \"invalid_input\".")
      .def_ro("iterations", &QpResult::iterations, "Iterations of the solve.")
      .def_ro("solve_us", &QpResult::solve_us, "Wall time of the C++ solve, us.")
      .def_ro("kkt_residual", &QpResult::kkt_residual, "KKT residual (absolute, inf-norm).")
      .def_ro("primal_residual", &QpResult::primal_residual, "|J x - d| and box violation, inf-norm.")
      .def_ro("dual_residual", &QpResult::dual_residual, "Stationarity residual, inf-norm.")
      .def("__repr__", [](const QpResult& r) {
        return "QpResult(status=" + std::string(r.status) + ", iterations=" + std::to_string(r.iterations) + ")";
      });

  nb::class_<PyQpSolver>(m, "QpSolver",
      "A QP solver sized once for n variables, m task rows and r inequality rows, reused over a "
      "sequence of QPs of that size (warm-started from the last solution, like proxsuite's "
      "dense.QP). method: \"active_set\" (default), \"projection\" or \"network\" (no rows). "
      "Keyword settings: tolerance, tolerance_rel, inaccurate_tolerance, max_iterations, "
      "time_cap_us (default 200; 0 = off), warm_start, scaling, active_set_steps, rank_tolerance, "
      "gamma, network_dt_s, network_substeps, network_max_substeps (docs/SOLVER.md).")
      .def(nb::init<int, int, int, const std::string&, const nb::kwargs&>(), nb::arg("n"),
           nb::arg("m"), nb::arg("r") = 0, nb::arg("method") = "active_set", nb::arg("settings"))
      .def("solve", &PyQpSolver::Solve, nb::arg("W"), nb::arg("b"), nb::arg("J"), nb::arg("d"),
           nb::arg("lower"), nb::arg("upper"), nb::arg("A").none() = nb::none(),
           nb::arg("a_lower").none() = nb::none(), nb::arg("a_upper").none() = nb::none(), kSolveDoc)
      .def("reset", &PyQpSolver::Reset, "Forget the warm start (and the network's state).")
      .def_prop_ro("n", &PyQpSolver::n)
      .def_prop_ro("m", &PyQpSolver::m)
      .def_prop_ro("r", &PyQpSolver::r)
      .def_prop_ro("method", &PyQpSolver::method);

  m.def("solve_qp",
        [](const InArray& W, const InArray& b, const InArray& J, const InArray& d, const InArray& lower,
           const InArray& upper, const OptArray& A, const OptArray& a_lower, const OptArray& a_upper,
           const std::string& method) {
          if (b.ndim() != 1) throw std::invalid_argument("b: expected shape (*,), got " + ShapeString(b));
          if (d.ndim() != 1) throw std::invalid_argument("d: expected shape (*,), got " + ShapeString(d));
          const int n = static_cast<int>(b.shape(0)), mm = static_cast<int>(d.shape(0));
          int r = 0;
          if (A) {
            if (A->ndim() != 2) throw std::invalid_argument("A: expected shape (*, " + std::to_string(n) +
                                                            "), got " + ShapeString(*A));
            r = static_cast<int>(A->shape(0));
          }
          if (n < 1) throw std::invalid_argument("b: expected at least 1 entry");
          // The sizes agree before a solver of that size is made (and cached).
          CheckShape(W, n, n, "W");
          CheckShape(J, mm, n, "J");
          CheckShape(lower, n, kVector, "lower");
          CheckShape(upper, n, kVector, "upper");
          if (A) CheckShape(*A, r, n, "A");
          PyQpSolver& solver = Cache().Get(n, mm, r, ParseMethod(method));
          solver.Reset();
          return solver.Solve(W, b, J, d, lower, upper, A, a_lower, a_upper);
        },
        nb::arg("W"), nb::arg("b"), nb::arg("J"), nb::arg("d"), nb::arg("lower"), nb::arg("upper"),
        nb::arg("A").none() = nb::none(), nb::arg("a_lower").none() = nb::none(), nb::arg("a_upper").none() = nb::none(),
        nb::arg("method") = "active_set",
        kSolveQpDoc);
}

}  // namespace lvi::python
