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

namespace {

// numpy.empty, looked up once (the module holds the GIL whenever it makes an array).
nb::handle NumpyEmpty() {
  // Kept for the life of the process (released, never decref'd at exit, after Python is gone).
  static nb::handle empty = nb::object(nb::module_::import_("numpy").attr("empty")).release();
  return empty;
}

// A new C-contiguous float64 array of the given shape and its first element.
OutArray NewArray(nb::object shape, double** data) {
  OutArray out{NumpyEmpty()(shape)};
  Py_buffer view;
  if (PyObject_GetBuffer(out.obj.ptr(), &view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) != 0)
    throw nb::python_error();
  *data = static_cast<double*>(view.buf);
  PyBuffer_Release(&view);  // the array (held in out) keeps its memory
  return out;
}

}  // namespace

OutArray NewVector(const double* data, long n) {
  double* buf = nullptr;
  OutArray out = NewArray(nb::int_(n), &buf);
  if (n > 0) std::memcpy(buf, data, static_cast<size_t>(n) * sizeof(double));
  return out;
}

OutArray NewVector(const Eigen::VectorXd& v) { return NewVector(v.data(), static_cast<long>(v.size())); }

OutArray NewMatrix(const Eigen::MatrixXd& m) {
  const long r = m.rows(), c = m.cols();
  double* buf = nullptr;
  OutArray out = NewArray(nb::make_tuple(r, c), &buf);
  if (r * c > 0)
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(buf, r, c) = m;
  return out;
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
