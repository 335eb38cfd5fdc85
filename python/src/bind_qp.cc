// lvictl.QpSolver, lvictl.QpResult, lvictl.solve_qp, and Scenario.solver_method: the ONLY file of
// the module that touches the QP solver's API (qp/qp_solver.h: qp::QpSolver, qp::Settings,
// qp::Method, qp::Info, qp::Status: qp/status.h). The Python names of the methods are the
// library's: "active_set", "projection" and "network".
//
// QpSolver.solve and solve_qp are the module's two hot calls (a few microseconds of C++ each):
// they are entered through CPython's vectorcall protocol directly (METH_FASTCALL |
// METH_KEYWORDS: the arguments as a C array, keywords matched by their interned names), not
// through nanobind's dispatcher; their result, a QpResult, is a pooled nanobind instance filled
// in place (its y and lam kept inline, made into arrays on first access). Their stub signatures
// come from python/stubs.pat (nanobind's stubgen reads their docstrings from here).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nanobind/stl/string.h>

#include "bindings.h"
#include "bind_qp.h"
#include "controller/control/scenario.h"
#include "convert.h"
#include "qp/all_finite.h"
#include "qp/qp_problem.h"
#include "qp/qp_solver.h"
#include "qp/status.h"

namespace lvi::python {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

qp::Method ParseMethod(const char* name) {
  qp::Method m{};
  const char* error = nullptr;
  if (!qp::ParseMethod(name, &m, &error)) {
    throw std::invalid_argument(std::string("method: unknown \"") + name + "\" (" + error + ")");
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

// The multipliers of one answer, y (m) then lam (r): inline up to kInline values (the QPs of
// the shipped arms), on the heap beyond.
class Multipliers {
 public:
  static constexpr long kInline = 24;
  void Assign(const Eigen::VectorXd& y, const Eigen::VectorXd& lam) {
    m_ = static_cast<long>(y.size());
    r_ = static_cast<long>(lam.size());
    double* p = inline_.data();
    if (m_ + r_ > kInline) {
      heap_.reset(new double[static_cast<size_t>(m_ + r_)]);
      p = heap_.get();
    }
    std::copy(y.data(), y.data() + m_, p);
    std::copy(lam.data(), lam.data() + r_, p + m_);
  }
  const double* y() const { return heap_ ? heap_.get() : inline_.data(); }
  const double* lam() const { return y() + m_; }
  long m() const { return m_; }
  long r() const { return r_; }

 private:
  long m_ = 0, r_ = 0;
  std::array<double, kInline> inline_;  // not zeroed: Assign writes what y() and lam() read
  std::unique_ptr<double[]> heap_;
};

// x is made as a NumPy array by the solve; y and lam are kept as values and made into arrays on
// first access (most callers read x only), then the same array on every access.
struct QpResult {
  nb::object x;
  double* x_data = nullptr;  // x's values (x made before or by the solve)
  Multipliers multipliers;
  nb::object y, lam;
  const char* status = "";  // qp::ToString's static strings
  int iterations = 0;
  double solve_us = 0.0;
  double kkt_residual = 0.0;
  double primal_residual = 0.0;
  double dual_residual = 0.0;
};

// The array of a lazily converted result field (made on first access, then kept).
OutArray Lazy(nb::object& slot, const double* values, long n) {
  if (!slot.is_valid()) slot = NewVector(values, n).obj;
  return OutArray{slot};
}

// QpResult's Python type (bound in BindQp; a module-lifetime object).
PyTypeObject* g_result_type = nullptr;

bool AllFinite(const Eigen::MatrixXd& a) { return lvi::qp::AllFinite(a.data(), static_cast<long>(a.size())); }
bool AllFinite(const Eigen::VectorXd& v) { return lvi::qp::AllFinite(v.data(), static_cast<long>(v.size())); }

// Finiteness and the largest |value| in one reduction: a double's bits with the sign cleared,
// read as an unsigned integer, order the non-negative doubles as their values do, and are at or
// above kExponent exactly for +-inf and NaN. So max(AbsBits) < kExponent means all finite, and
// then it is the bits of the largest |value| (an integer max: no dependency on FP compares).
constexpr uint64_t kExponent = 0x7ff0000000000000ULL;
inline uint64_t AbsBits(double v) {
  uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  return bits & ~(uint64_t{1} << 63);
}
inline double FromBits(uint64_t bits) {
  double v = 0.0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

// Copies a checked-shape array into Eigen's column-major storage (any strides; a C-ordered one
// in one transposing pass) and returns the largest AbsBits of its values (see kExponent).
uint64_t CopyMatrix(const InArray& a, Eigen::MatrixXd& out) {
  const long r = static_cast<long>(a.shape(0)), c = static_cast<long>(a.shape(1));
  if (out.rows() != r || out.cols() != c) out.resize(r, c);
  const double* p = a.data();
  const int64_t s0 = a.stride(0), s1 = a.stride(1);
  uint64_t top = 0;
  if (s1 == 1 && s0 == c) {  // C order: the values are one contiguous run
    out = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(p, r, c);
    for (long k = 0; k < r * c; ++k) top = std::max(top, AbsBits(p[k]));
    return top;
  }
  for (long j = 0; j < c; ++j) {
    for (long i = 0; i < r; ++i) {
      out(i, j) = p[i * s0 + j * s1];
      top = std::max(top, AbsBits(out(i, j)));
    }
  }
  return top;
}
// The same for a vector (contiguous or strided).
uint64_t CopyVector(const InArray& a, Eigen::VectorXd& out) {
  const long n = static_cast<long>(a.shape(0));
  if (out.size() != n) out.resize(n);
  const double* p = a.data();
  const int64_t s = a.stride(0);
  if (s == 1) {
    std::memcpy(out.data(), p, static_cast<size_t>(n) * sizeof(double));
  } else {
    for (long i = 0; i < n; ++i) out[i] = p[i * s];
  }
  uint64_t top = 0;
  for (long i = 0; i < n; ++i) top = std::max(top, AbsBits(out[i]));
  return top;
}
// True when lo, hi are bounds CheckBounds takes (each pair: no NaN, lo not +inf, hi not -inf).
bool BoundsOk(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  bool ok = true;
  for (long i = 0; i < lo.size(); ++i) ok &= (lo[i] < kInf) & (hi[i] > -kInf);  // false for NaN too
  return ok;
}

// True when the factorization W = L D L' (L unit lower triangular) runs through with every
// pivot D_jj > 0 (W symmetric: its lower triangle is read). It is the Cholesky factorization
// without its square roots (Cholesky's L = L D^1/2, the same pivots), so it has Cholesky's
// backward stability: success means W + E is positive definite with |E| of order n * 1e-16 * |W|,
// so W's smallest eigenvalue is far above lvi_qp's -1e-12 |W|. `scratch` holds 2 n * n values:
// L and L D, each row-major (each row's partial sums read contiguously).
bool LdltSucceeds(const Eigen::MatrixXd& W, double* scratch) {
  const long n = W.rows();
  double* l = scratch;       // L(i, k), k < i
  double* u = scratch + n * n;  // L(i, k) D_kk, k < i
  for (long j = 0; j < n; ++j) {
    const double* lj = l + j * n;
    const double* uj = u + j * n;
    double pivot = W(j, j);
    for (long k = 0; k < j; ++k) pivot -= uj[k] * lj[k];
    if (!(pivot > 0.0)) return false;
    const double inv = 1.0 / pivot;
    for (long i = j + 1; i < n; ++i) {
      const double* ui = u + i * n;
      double v = W(i, j);
      for (long k = 0; k < j; ++k) v -= ui[k] * lj[k];
      u[i * n + j] = v;
      l[i * n + j] = v * inv;
    }
  }
  return true;
}

[[noreturn]] void NotFinite(const Eigen::MatrixXd& a, const char* what) {
  for (long i = 0; i < a.rows(); ++i)
    for (long j = 0; j < a.cols(); ++j)
      if (!std::isfinite(a(i, j)))
        throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "][" +
                                    std::to_string(j) + "] is not finite");
  throw std::logic_error(std::string(what) + ": no value is not finite");
}
[[noreturn]] void NotFinite(const Eigen::VectorXd& v, const char* what) {
  for (long i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] is not finite");
  throw std::logic_error(std::string(what) + ": no value is not finite");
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

// The arrays of one solve, as the caller passed them (A, a_lower, a_upper: all or none).
struct QpArrays {
  InArray W, b, J, d, lower, upper, A, a_lower, a_upper;
  int rows_given = 0;  // how many of A, a_lower, a_upper were given (not None)
};

// A solver sized once (n, m, r) and reused: warm starts carry over between solve() calls.
class PyQpSolver {
 public:
  PyQpSolver(int n, int m, int r, const std::string& method, const nb::kwargs& kwargs)
      : settings_(MakeSettings(method, kwargs)),
        solver_(Checked(n, m, r), m, r, settings_),
        qp_(n, m, r),
        ldlt_(2 * static_cast<size_t>(n) * static_cast<size_t>(n)),
        convex_w_(static_cast<size_t>(n) * static_cast<size_t>(n)),
        eig_(n) {}

  // Checks and solves; the answer into *res (every field; res->x made here unless the caller
  // made it, an array of n values). Throws std::invalid_argument for a wrong shape or value (the
  // message names the argument).
  void Solve(const QpArrays& in, QpResult* res) {
    const long n = qp_.n(), m = qp_.m(), r = qp_.r();
    CheckShape(in.W, n, n, "W");
    CheckShape(in.b, n, kVector, "b");
    CheckShape(in.J, m, n, "J");
    CheckShape(in.d, m, kVector, "d");
    CheckShape(in.lower, n, kVector, "lower");
    CheckShape(in.upper, n, kVector, "upper");
    if (in.rows_given != 0 && in.rows_given != 3)
      throw std::invalid_argument("inequality rows need all of A, a_lower, a_upper");
    if (in.rows_given == 0 && r > 0)
      throw std::invalid_argument("A: this solver was made for " + std::to_string(r) +
                                  " inequality rows; pass A, a_lower, a_upper");
    if (in.rows_given == 3) {
      CheckShape(in.A, r, n, "A");
      CheckShape(in.a_lower, r, kVector, "a_lower");
      CheckShape(in.a_upper, r, kVector, "a_upper");
    }
    // Each array: its copy and its largest AbsBits (finiteness, and W's largest |value|, the
    // symmetry test's scale). Only when a test fails are the values checked again, in order, for
    // the message of the first bad one.
    const uint64_t w_top = CopyMatrix(in.W, qp_.W);
    uint64_t top = w_top;
    top = std::max(top, CopyVector(in.b, qp_.b));
    top = std::max(top, CopyMatrix(in.J, qp_.J));
    top = std::max(top, CopyVector(in.d, qp_.d));
    CopyVector(in.lower, qp_.xi_lower);  // +-inf allowed: BoundsOk tests them
    CopyVector(in.upper, qp_.xi_upper);
    if (in.rows_given == 3) {
      top = std::max(top, CopyMatrix(in.A, qp_.A));
      CopyVector(in.a_lower, qp_.a_lower);
      CopyVector(in.a_upper, qp_.a_upper);
    }
    if (top >= kExponent || !BoundsOk(qp_.xi_lower, qp_.xi_upper) || !BoundsOk(qp_.a_lower, qp_.a_upper)) {
      if (!AllFinite(qp_.W)) NotFinite(qp_.W, "W");
      if (!AllFinite(qp_.b)) NotFinite(qp_.b, "b");
      if (!AllFinite(qp_.J)) NotFinite(qp_.J, "J");
      if (!AllFinite(qp_.d)) NotFinite(qp_.d, "d");
      if (!AllFinite(qp_.A)) NotFinite(qp_.A, "A");
      CheckBounds(qp_.xi_lower, qp_.xi_upper, "lower", "upper");
      CheckBounds(qp_.a_lower, qp_.a_upper, "a_lower", "a_upper");
    }
    const double scale = std::max(1.0, FromBits(w_top));  // W's largest |value| (all finite here)
    for (long i = 0; i < n; ++i)
      for (long j = i + 1; j < n; ++j)
        if (std::abs(qp_.W(i, j) - qp_.W(j, i)) > 1e-12 * scale)
          throw std::invalid_argument("W is not symmetric: W[" + std::to_string(i) + "][" +
                                      std::to_string(j) + "] != W[" + std::to_string(j) + "][" +
                                      std::to_string(i) + "]");
    CheckConvex(scale);
    const qp::Info& info = solver_.Solve(qp_);
    if (res->x_data == nullptr) res->x = NewVector(n, &res->x_data).obj;
    std::memcpy(res->x_data, solver_.x().data(), static_cast<size_t>(n) * sizeof(double));
    res->multipliers.Assign(solver_.y(), solver_.lambda());
    res->status = qp::ToString(info.status);
    res->iterations = info.iterations;
    res->solve_us = info.solve_us;
    res->kkt_residual = info.kkt_residual;
    res->primal_residual = info.primal_residual;
    res->dual_residual = info.dual_residual;
  }

  void Reset() { solver_.Reset(); }
  int n() const { return qp_.n(); }
  int m() const { return qp_.m(); }
  int r() const { return qp_.r(); }
  std::string method() const { return MethodName(settings_.method); }

 private:
  // Convex: W positive semidefinite, as lvi_qp decides it (smallest eigenvalue not below
  // -1e-12 |W|). A W bit for bit the last one found convex passes at once (a solver reused
  // with a constant W). Otherwise an LDL' factorization that succeeds proves W positive
  // definite, far inside that bound, at a small fraction of an eigenvalue solve; only a W it
  // fails on (semidefinite, indefinite) goes to the eigenvalues.
  void CheckConvex(double scale) {
    const size_t bytes = static_cast<size_t>(qp_.W.size()) * sizeof(double);
    if (convex_known_ && std::memcmp(qp_.W.data(), convex_w_.data(), bytes) == 0) return;
    if (!LdltSucceeds(qp_.W, ldlt_.data())) {
      eig_.compute(qp_.W, Eigen::EigenvaluesOnly);
      if (eig_.info() != Eigen::Success || eig_.eigenvalues()[0] < -1e-12 * scale)
        throw std::invalid_argument("W is not positive semidefinite (smallest eigenvalue " +
                                    std::to_string(eig_.eigenvalues()[0]) + ")");
    }
    std::memcpy(convex_w_.data(), qp_.W.data(), bytes);
    convex_known_ = true;
  }

  static qp::Settings MakeSettings(const std::string& method, const nb::kwargs& kwargs) {
    qp::Settings s;
    s.method = ParseMethod(method.c_str());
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
  std::vector<double> ldlt_;      // LdltSucceeds' factors (2 n * n)
  std::vector<double> convex_w_;  // the last W found convex (n * n; valid when convex_known_)
  bool convex_known_ = false;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_;
};

// solve_qp's solvers, one per (n, m, r, method), made on first use and reset before each solve:
// a cold solve with default settings, as a new solver gives, without building one per call.
// Kept for the life of the process (the module holds the GIL whenever it touches them); at most
// kMaxCached sizes (the oldest is dropped past that).
class SolverCache {
 public:
  PyQpSolver& Get(int n, int m, int r, qp::Method method) {
    for (auto& e : entries_) {
      if (e.n == n && e.m == m && e.r == r && e.method == method) {
        last_n_ = n;
        return *e.solver;
      }
    }
    auto solver = std::make_unique<PyQpSolver>(n, m, r, MethodName(method), nb::kwargs());
    if (entries_.size() >= kMaxCached) entries_.erase(entries_.begin());
    entries_.push_back({n, m, r, method, std::move(solver)});
    last_n_ = n;
    return *entries_.back().solver;
  }
  // n of the solver Get returned last (0 before the first).
  int last_n() const { return last_n_; }

 private:
  int last_n_ = 0;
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

// ---- The vectorcall entry points of QpSolver.solve and solve_qp ---------------------------

// Their parameters, in order (solve takes the first nine, solve_qp all ten).
enum Param { kW, kB, kJ, kD, kLower, kUpper, kA, kALower, kAUpper, kMethod, kNumParams };
constexpr int kRequired = 6;  // W .. upper; the rest default to None ("active_set" for method)
constexpr const char* kParamNames[kNumParams] = {"W",  "b", "J",       "d",       "lower",
                                                 "upper", "A", "a_lower", "a_upper", "method"};
PyObject* g_param_names[kNumParams] = {};  // interned at BindQp (module lifetime)

// The arguments of one call: borrowed references, nullptr for a parameter not given.
// False with CPython's TypeError set for a call the signature does not take.
bool ParseArgs(const char* fn, int nparams, PyObject* const* args, size_t nargsf, PyObject* kwnames,
               PyObject** out) {
  const Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
  if (nargs > nparams) {
    PyErr_Format(PyExc_TypeError, "%s() takes at most %d positional arguments (%zd given)", fn, nparams, nargs);
    return false;
  }
  for (Py_ssize_t i = 0; i < nargs; ++i) out[i] = args[i];
  const Py_ssize_t nkw = kwnames != nullptr ? PyTuple_GET_SIZE(kwnames) : 0;
  for (Py_ssize_t k = 0; k < nkw; ++k) {
    PyObject* key = PyTuple_GET_ITEM(kwnames, k);
    int i = 0;
    while (i < nparams && key != g_param_names[i]) ++i;  // interned names: the common case
    if (i == nparams) {                                   // a name made at run time
      i = 0;
      while (i < nparams && PyUnicode_Compare(key, g_param_names[i]) != 0) ++i;
      if (PyErr_Occurred()) return false;
    }
    if (i == nparams) {
      PyErr_Format(PyExc_TypeError, "%s() got an unexpected keyword argument '%U'", fn, key);
      return false;
    }
    if (out[i] != nullptr) {
      PyErr_Format(PyExc_TypeError, "%s() got multiple values for argument '%s'", fn, kParamNames[i]);
      return false;
    }
    out[i] = args[nargs + k];
  }
  for (int i = 0; i < kRequired; ++i) {
    if (out[i] == nullptr) {
      PyErr_Format(PyExc_TypeError, "%s() missing required argument '%s' (pos %d)", fn, kParamNames[i], i + 1);
      return false;
    }
  }
  return true;
}

// How many argument objects a vectorcall passed (positional and keyword values), at most `cap`.
int ArgCount(Py_ssize_t nargsf, PyObject* kwnames, int cap) {
  const Py_ssize_t n = PyVectorcall_NARGS(nargsf) + (kwnames != nullptr ? PyTuple_GET_SIZE(kwnames) : 0);
  return static_cast<int>(std::min<Py_ssize_t>(n, cap));
}

// The arrays of a parsed call, read in place or converted (the copies are released with it).
class CallArrays {
 public:
  ~CallArrays() {
    for (PyObject* c : copies_) Py_XDECREF(c);
  }
  // False with a TypeError set for an argument that is not an array NumPy casts safely to float64.
  bool Load(const char* fn, PyObject* const* obj, QpArrays& out) {
    InArray* slots[] = {&out.W, &out.b, &out.J, &out.d, &out.lower, &out.upper, &out.A, &out.a_lower, &out.a_upper};
    for (int i = 0; i < kMethod; ++i) {
      PyObject* o = obj[i];
      if (i >= kRequired) {
        if (o == nullptr || o == Py_None) continue;
        ++out.rows_given;
      }
      if (o == Py_None || !ImportArray(o, true, *slots[i], &copies_[i])) {
        PyErr_Format(PyExc_TypeError,
                     "%s(): %s: expected a float64 array (or an array or buffer NumPy casts safely "
                     "to float64), got %s", fn, kParamNames[i], Py_TYPE(o)->tp_name);
        return false;
      }
    }
    for (InArray* a : slots) PrefetchValues(*a);  // the copies and checks read them next
    return true;
  }

 private:
  std::array<PyObject*, kMethod> copies_{};
};

// The Python exception of a C++ one, as nanobind's dispatcher maps them; returns nullptr.
PyObject* RaisePythonError() noexcept {
  try {
    throw;
  } catch (nb::python_error& e) {
    e.restore();
  } catch (const std::invalid_argument& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::domain_error& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::length_error& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::out_of_range& e) {
    PyErr_SetString(PyExc_IndexError, e.what());
  } catch (const std::overflow_error& e) {
    PyErr_SetString(PyExc_OverflowError, e.what());
  } catch (const std::bad_alloc&) {
    PyErr_NoMemory();
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  } catch (...) {
    PyErr_SetString(PyExc_SystemError, "unknown C++ exception");
  }
  return nullptr;
}

// A new QpResult (a pooled instance, constructed in place) in *out; false with a Python error
// set when that fails. Made before the arrays are read, while their cache misses are pending.
bool NewResult(nb::object* out, QpResult** res) noexcept {
  try {
    *out = nb::inst_alloc(nb::handle(reinterpret_cast<PyObject*>(g_result_type)));
    *res = new (nb::inst_ptr<QpResult>(*out)) QpResult();
    nb::inst_mark_ready(*out);  // from here its destructor runs when it is released
    return true;
  } catch (...) {
    RaisePythonError();
    return false;
  }
}

// One solve into `out` (from NewResult): a new reference to it, or nullptr with a Python error set
// when the solve throws (`out` is then released with its caller's reference).
PyObject* SolveInto(PyQpSolver& solver, const QpArrays& in, nb::object& out, QpResult* res) noexcept {
  try {
    solver.Solve(in, res);
    return out.release().ptr();
  } catch (...) {
    return RaisePythonError();
  }
}

PyObject* SolveEntry(PyObject* self, PyObject* const* args, Py_ssize_t nargsf, PyObject* kwnames) {
  // self: a QpSolver (the method descriptor checks its type); ready unless __init__ never ran.
  if (!nb::inst_ready(self)) {
    PyErr_SetString(PyExc_TypeError, "QpSolver.solve(): this QpSolver was not initialized (__init__ did not run)");
    return nullptr;
  }
  // The arrays' headers load (hints for every argument as it came, before the arguments are
  // parsed) while the result and its x are made; then their shapes and values.
  PrefetchHeaders(args, ArgCount(nargsf, kwnames, kMethod));
  PyObject* obj[kNumParams] = {};
  if (!ParseArgs("solve", kMethod, args, static_cast<size_t>(nargsf), kwnames, obj)) return nullptr;
  PyQpSolver& solver = *nb::inst_ptr<PyQpSolver>(self);
  nb::object out;
  QpResult* res = nullptr;
  if (!NewResult(&out, &res)) return nullptr;
  try {
    res->x = NewVector(solver.n(), &res->x_data).obj;
  } catch (...) {
    return RaisePythonError();
  }
  PrefetchBlocks(obj, kMethod);
  QpArrays in;
  CallArrays arrays;
  if (!arrays.Load("solve", obj, in)) return nullptr;
  return SolveInto(solver, in, out, res);
}

// The method name of solve_qp's `method` argument (a str), or nullptr with a TypeError set.
const char* MethodArg(PyObject* o) {
  if (o == nullptr) return "active_set";
  if (!PyUnicode_Check(o)) {
    PyErr_Format(PyExc_TypeError, "solve_qp(): method: expected a str, got %s", Py_TYPE(o)->tp_name);
    return nullptr;
  }
  return PyUnicode_AsUTF8(o);  // nullptr with an error set for a str that is not UTF-8
}

PyObject* SolveQpEntry(PyObject*, PyObject* const* args, Py_ssize_t nargsf, PyObject* kwnames) {
  // As in SolveEntry: the headers load while the result is made, x with the size of the last
  // solve_qp (a sequence of QPs of one size; remade by the solve if this one's n differs).
  PrefetchHeaders(args, ArgCount(nargsf, kwnames, kNumParams));
  PyObject* obj[kNumParams] = {};
  if (!ParseArgs("solve_qp", kNumParams, args, static_cast<size_t>(nargsf), kwnames, obj)) return nullptr;
  const char* method = MethodArg(obj[kMethod]);
  if (method == nullptr) return nullptr;
  nb::object out;
  QpResult* res = nullptr;
  if (!NewResult(&out, &res)) return nullptr;
  const int last_n = Cache().last_n();
  if (last_n > 0) {
    try {
      res->x = NewVector(last_n, &res->x_data).obj;
    } catch (...) {
      return RaisePythonError();
    }
  }
  PrefetchBlocks(obj, kMethod);
  QpArrays in;
  CallArrays arrays;
  if (!arrays.Load("solve_qp", obj, in)) return nullptr;
  try {
    // The sizes come from b, d and A, and agree before a solver of that size is made (and cached).
    if (in.b.ndim() != 1) throw std::invalid_argument("b: expected shape (*,), got " + ShapeString(in.b));
    if (in.d.ndim() != 1) throw std::invalid_argument("d: expected shape (*,), got " + ShapeString(in.d));
    const int n = static_cast<int>(in.b.shape(0)), mm = static_cast<int>(in.d.shape(0));
    const bool with_a = obj[kA] != nullptr && obj[kA] != Py_None;
    int r = 0;
    if (with_a) {
      if (in.A.ndim() != 2)
        throw std::invalid_argument("A: expected shape (*, " + std::to_string(n) + "), got " + ShapeString(in.A));
      r = static_cast<int>(in.A.shape(0));
    }
    if (n < 1) throw std::invalid_argument("b: expected at least 1 entry");
    CheckShape(in.W, n, n, "W");
    CheckShape(in.J, mm, n, "J");
    CheckShape(in.lower, n, kVector, "lower");
    CheckShape(in.upper, n, kVector, "upper");
    if (with_a) CheckShape(in.A, r, n, "A");
    PyQpSolver& solver = Cache().Get(n, mm, r, ParseMethod(method));
    if (n != last_n) {  // x was made for another size (or not at all)
      res->x = nb::object();
      res->x_data = nullptr;
    }
    solver.Reset();
    return SolveInto(solver, in, out, res);
  } catch (...) {
    return RaisePythonError();
  }
}

const char* const kSolveDoc =
    "solve($self, W, b, J, d, lower, upper, A=None, a_lower=None, a_upper=None)\n--\n\n"
    "Solves  min 1/2 x'Wx + b'x  s.t.  J x = d, lower <= x <= upper, a_lower <= A x <= a_upper.\n"
    "W (n, n) symmetric positive semidefinite, b (n,), J (m, n), d (m,), lower/upper (n,) with -inf/+inf "
    "for no bound; A (r, n), a_lower/a_upper (r,) optional (all three or none). float64 arrays "
    "(other dtypes converted). Returns a QpResult: x, y (task multipliers), lam (row multipliers), "
    "status (\"solved\", \"inaccurate\", \"infeasible\", \"unbounded\", \"max_iterations\", "
    "\"invalid_input\": lvi_qp's strings), iterations, solve_us. ValueError for a wrong shape, NaN/Inf, W not symmetric or not "
    "positive semidefinite.";
const char* const kSolveQpDoc =
    "solve_qp(W, b, J, d, lower, upper, A=None, a_lower=None, a_upper=None, method='active_set')\n--\n\n"
    "One cold solve with default settings (as lvi_qp) of the QP described in QpSolver.solve: "
    "solve_qp(W, b, J, d, lower, upper, A=None, a_lower=None, a_upper=None, method=\"active_set\").";

PyMethodDef kSolveDef = {"solve", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(SolveEntry)),
                         METH_FASTCALL | METH_KEYWORDS, kSolveDoc};
PyMethodDef kSolveQpDef = {"solve_qp", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(SolveQpEntry)),
                           METH_FASTCALL | METH_KEYWORDS, kSolveQpDoc};

}  // namespace

std::string ScenarioSolverMethod(const control::Scenario& s) { return MethodName(s.solver.method); }
void SetScenarioSolverMethod(control::Scenario& s, const std::string& method) {
  s.solver.method = ParseMethod(method.c_str());
}

void BindQp(nb::module_& m) {
  for (int i = 0; i < kNumParams; ++i) {
    g_param_names[i] = PyUnicode_InternFromString(kParamNames[i]);
    if (g_param_names[i] == nullptr) throw nb::python_error();
  }

  auto result = nb::class_<QpResult>(m, "QpResult", "The answer of solve_qp / QpSolver.solve.", nb::pooled())
      .def_prop_ro("x", [](const QpResult& r) { return OutArray{r.x}; }, "Solution (n,) float64.")
      .def_prop_ro("y", [](QpResult& r) { return Lazy(r.y, r.multipliers.y(), r.multipliers.m()); },
                   "Multipliers of J x = d (m,).")
      .def_prop_ro("lam", [](QpResult& r) { return Lazy(r.lam, r.multipliers.lam(), r.multipliers.r()); },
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
  g_result_type = reinterpret_cast<PyTypeObject*>(result.ptr());

  auto solver = nb::class_<PyQpSolver>(m, "QpSolver",
      "A QP solver sized once for n variables, m task rows and r inequality rows, reused over a "
      "sequence of QPs of that size (warm-started from the last solution, like proxsuite's "
      "dense.QP). method: \"active_set\" (default), \"projection\" or \"network\" (no rows). "
      "Keyword settings: tolerance, tolerance_rel, inaccurate_tolerance, max_iterations, "
      "time_cap_us (default 200; 0 = off), warm_start, scaling, active_set_steps, rank_tolerance, "
      "gamma, network_dt_s, network_substeps, network_max_substeps (docs/SOLVER.md).")
      .def(nb::init<int, int, int, const std::string&, const nb::kwargs&>(), nb::arg("n"),
           nb::arg("m"), nb::arg("r") = 0, nb::arg("method") = "active_set", nb::arg("settings"));
  // solve: a method descriptor of the vectorcall entry (it checks that self is a QpSolver).
  nb::object solve = nb::steal(PyDescr_NewMethod(reinterpret_cast<PyTypeObject*>(solver.ptr()), &kSolveDef));
  if (!solve.is_valid()) throw nb::python_error();
  solver.attr("solve") = solve;
  solver.def("reset", &PyQpSolver::Reset, "Forget the warm start (and the network's state).")
      .def_prop_ro("n", &PyQpSolver::n)
      .def_prop_ro("m", &PyQpSolver::m)
      .def_prop_ro("r", &PyQpSolver::r)
      .def_prop_ro("method", &PyQpSolver::method);

  nb::object solve_qp = nb::steal(PyCFunction_NewEx(&kSolveQpDef, nullptr, m.attr("__name__").ptr()));
  if (!solve_qp.is_valid()) throw nb::python_error();
  m.attr("solve_qp") = solve_qp;
}

}  // namespace lvi::python
