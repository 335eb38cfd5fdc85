// lvictl._lvictl: the extension module of the Python package lvictl (docs/PYTHON.md).
// The pieces are bound in bind_*.cc; this file maps the project's exceptions to Python's and
// holds the NumPy conversions (convert.h).
#include <cstring>
#include <filesystem>
#include <string>

#include "convert.h"
#include "bindings.h"
#include "controller/control/scenario.h"
#include "model/arm_model.h"

namespace lvi::python {

std::string ShapeString(const InArray& a) {
  std::string s = "(";
  for (size_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

namespace {

std::string Expected(long rows, long cols) {
  auto dim = [](long d) { return d < 0 ? std::string("*") : std::to_string(d); };
  return cols == -2 ? "(" + dim(rows) + ",)" : "(" + dim(rows) + ", " + dim(cols) + ")";
}

}  // namespace

void ToVector(const InArray& a, long n, const char* what, Eigen::VectorXd& out) {
  if (a.ndim() != 1 || (n >= 0 && static_cast<long>(a.shape(0)) != n)) {
    throw std::invalid_argument(std::string(what) + ": expected shape " + Expected(n, -2) + ", got " +
                                ShapeString(a));
  }
  const long len = static_cast<long>(a.shape(0));
  if (out.size() != len) out.resize(len);
  const double* p = a.data();
  const int64_t s = a.stride(0);
  for (long i = 0; i < len; ++i) out[i] = p[i * s];
}

void ToMatrix(const InArray& a, long rows, long cols, const char* what, Eigen::MatrixXd& out) {
  if (a.ndim() != 2 || (rows >= 0 && static_cast<long>(a.shape(0)) != rows) ||
      (cols >= 0 && static_cast<long>(a.shape(1)) != cols)) {
    throw std::invalid_argument(std::string(what) + ": expected shape " + Expected(rows, cols) +
                                ", got " + ShapeString(a));
  }
  const long r = static_cast<long>(a.shape(0)), c = static_cast<long>(a.shape(1));
  if (out.rows() != r || out.cols() != c) out.resize(r, c);
  const double* p = a.data();
  const int64_t s0 = a.stride(0), s1 = a.stride(1);
  for (long j = 0; j < c; ++j)
    for (long i = 0; i < r; ++i) out(i, j) = p[i * s0 + j * s1];
}

OutArray NewVector(const double* data, long n) {
  double* buf = new double[static_cast<size_t>(n > 0 ? n : 1)];
  if (n > 0) std::memcpy(buf, data, static_cast<size_t>(n) * sizeof(double));
  nb::capsule owner(buf, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return OutArray(buf, {static_cast<size_t>(n)}, owner);
}

OutArray NewVector(const Eigen::VectorXd& v) { return NewVector(v.data(), static_cast<long>(v.size())); }

OutArray NewMatrix(const Eigen::MatrixXd& m) {
  const long r = m.rows(), c = m.cols();
  double* buf = new double[static_cast<size_t>(r * c > 0 ? r * c : 1)];
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(buf, r, c) = m;
  nb::capsule owner(buf, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return OutArray(buf, {static_cast<size_t>(r), static_cast<size_t>(c)}, owner);
}

}  // namespace lvi::python

NB_MODULE(_lvictl, m) {
  namespace nb = nanobind;
  m.doc() = "lvictl's C++ core (model, QP solvers, schemes, simulator, message authentication); "
            "import lvictl, not this module.";
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const lvi::python::FileMissing& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const lvi::model::ModelError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const lvi::control::ScenarioError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  lvi::python::BindModel(m);
  lvi::python::BindQp(m);
  lvi::python::BindControl(m);
  lvi::python::BindAuth(m);
}
