// lvictl._lvictl: the extension module of the Python package lvictl (docs/PYTHON.md).
// The pieces are bound in bind_*.cc; this file maps the project's exceptions to Python's and
// holds the NumPy conversions (convert.h).
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "convert.h"
// NumPy's C API, used in this file only (so no PY_ARRAY_UNIQUE_SYMBOL across files).
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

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
  return cols == kVector ? "(" + dim(rows) + ",)" : "(" + dim(rows) + ", " + dim(cols) + ")";
}

}  // namespace

void ShapeError(const InArray& a, long rows, long cols, const char* what) {
  throw std::invalid_argument(std::string(what) + ": expected shape " + Expected(rows, cols) + ", got " +
                              ShapeString(a));
}

void ToVector(const InArray& a, long n, const char* what, Eigen::VectorXd& out) {
  CheckShape(a, n, kVector, what);
  const long len = static_cast<long>(a.shape(0));
  if (out.size() != len) out.resize(len);
  const double* p = a.data();
  const int64_t s = a.stride(0);
  if (s == 1) {
    out = Eigen::Map<const Eigen::VectorXd>(p, len);
    return;
  }
  for (long i = 0; i < len; ++i) out[i] = p[i * s];
}

void ToMatrix(const InArray& a, long rows, long cols, const char* what, Eigen::MatrixXd& out) {
  CheckShape(a, rows, cols, what);
  const long r = static_cast<long>(a.shape(0)), c = static_cast<long>(a.shape(1));
  if (out.rows() != r || out.cols() != c) out.resize(r, c);
  const double* p = a.data();
  const int64_t s0 = a.stride(0), s1 = a.stride(1);
  if (s1 == 1 && s0 == c) {  // C order (NumPy's default)
    out = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(p, r, c);
    return;
  }
  for (long j = 0; j < c; ++j)
    for (long i = 0; i < r; ++i) out(i, j) = p[i * s0 + j * s1];
}

bool ImportArray(PyObject* obj, bool convert, InArray& out, PyObject** copy) {
  *copy = nullptr;
  auto take = [&out](PyArrayObject* a) {
    const int nd = PyArray_NDIM(a);
    for (int i = 0; i < nd; ++i)
      if (PyArray_STRIDES(a)[i] % static_cast<npy_intp>(sizeof(double)) != 0) return false;
    out.ndim_ = nd;
    out.shape_ = PyArray_DIMS(a);
    out.strides_ = PyArray_STRIDES(a);
    out.data_ = static_cast<const double*>(PyArray_DATA(a));
    return true;
  };
  if (PyArray_Check(obj)) {
    auto* a = reinterpret_cast<PyArrayObject*>(obj);
    if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_ISALIGNED(a) && PyArray_ISNOTSWAPPED(a) && take(a))
      return true;
  }
  if (!convert || (!PyArray_Check(obj) && !PyObject_CheckBuffer(obj))) return false;
  // A float64 copy in C order (NumPy's safe casts; FromAny steals the descriptor reference).
  PyObject* c = PyArray_FromAny(obj, PyArray_DescrFromType(NPY_DOUBLE), 0, 0,
                                NPY_ARRAY_CARRAY_RO | NPY_ARRAY_ENSURECOPY, nullptr);
  if (c == nullptr) {
    PyErr_Clear();
    return false;
  }
  *copy = c;
  return take(reinterpret_cast<PyArrayObject*>(c));
}

bool ImportArray(PyObject* obj, bool convert, InArray& out, nb::detail::cleanup_list* cleanup) {
  if (convert && cleanup == nullptr) convert = false;
  PyObject* copy = nullptr;
  const bool ok = ImportArray(obj, convert, out, &copy);
  if (copy != nullptr) cleanup->append(copy);  // the call's reference: released after it
  return ok;
}

void PrefetchHeaders(PyObject* const* objs, int count) {
  for (int i = 0; i < count; ++i) {
    if (objs[i] == nullptr) continue;
    const char* h = reinterpret_cast<const char*>(objs[i]);
    __builtin_prefetch(h);
    __builtin_prefetch(h + 64);  // data .. flags span at most two lines
  }
}

namespace {

// The lines of values PrefetchBlocks hints for each array before its shape is known: as many as a
// small QP's arrays take (a matrix up to 8 x 8, a vector up to 8 values, either straddling a line).
constexpr uintptr_t kLineBytes = 64;
constexpr int kMatrixLines = 9, kVectorLines = 2;
int HintedLines(int ndim) { return ndim == 2 ? kMatrixLines : kVectorLines; }

}  // namespace

void PrefetchBlocks(PyObject* const* objs, int count) {
  // The values' extent needs the shape, one miss later: so their first lines now (HintedLines),
  // and PrefetchValues the rest of a larger array after the import.
  for (int i = 0; i < count; ++i) {
    if (objs[i] == nullptr || !PyArray_Check(objs[i])) continue;
    auto* a = reinterpret_cast<PyArrayObject*>(objs[i]);
    __builtin_prefetch(PyArray_DIMS(a));  // the shape and strides: one block
    const uintptr_t data = reinterpret_cast<uintptr_t>(PyArray_DATA(a));
    const int lines = HintedLines(PyArray_NDIM(a));
    for (int k = 0; k < lines; ++k)  // as integers: a hint may reach past the values
      __builtin_prefetch(reinterpret_cast<const void*>(data + static_cast<uintptr_t>(k) * kLineBytes));
  }
}

void PrefetchValues(const InArray& a) {
  if (a.data() == nullptr) return;
  // The span of the values, from the lowest to the highest address any stride reaches.
  int64_t lo = 0, hi = 0;
  for (size_t i = 0; i < a.ndim(); ++i) {
    if (a.shape(i) == 0) return;
    const int64_t reach = static_cast<int64_t>(a.shape(i) - 1) * a.stride(i);
    (reach < 0 ? lo : hi) += reach;
  }
  constexpr int64_t kLine = 64 / static_cast<int64_t>(sizeof(double)), kMaxLines = 16;
  if (hi - lo > kLine * kMaxLines) return;  // large arrays: the hardware prefetcher streams them
  if (lo == 0 && hi < HintedLines(static_cast<int>(a.ndim())) * kLine) return;  // PrefetchBlocks' already
  // Addresses as integers: a hint may reach past the array's end (a prefetch never faults).
  const uintptr_t base = reinterpret_cast<uintptr_t>(a.data());
  for (int64_t k = lo; k <= hi + kLine - 1; k += kLine)
    __builtin_prefetch(reinterpret_cast<const void*>(base + static_cast<uintptr_t>(k * 8)));
}

void InitNumpy() {
  if (_import_array() < 0) throw nb::python_error();
}

namespace {

// A new C-contiguous float64 array of the given shape and its first element.
OutArray NewArray(int nd, npy_intp* dims, double** data) {
  // NumPy's float64 descriptor (a static singleton: new references to it, never freed); taken
  // once, as PyArray_SimpleNew would look it up on every call. NewFromDescr steals a reference.
  static PyArray_Descr* const kFloat64 = PyArray_DescrFromType(NPY_DOUBLE);
  Py_INCREF(kFloat64);
  PyObject* a = PyArray_NewFromDescr(&PyArray_Type, kFloat64, nd, dims, nullptr, nullptr, 0, nullptr);
  if (a == nullptr) throw nb::python_error();
  *data = static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(a)));
  return OutArray{nb::steal(a)};
}

}  // namespace

OutArray NewVector(const double* data, long n) {
  double* buf = nullptr;
  npy_intp dims[1] = {n};
  OutArray out = NewArray(1, dims, &buf);
  if (n > 0) std::memcpy(buf, data, static_cast<size_t>(n) * sizeof(double));
  return out;
}

OutArray NewVector(long n, double** data) {
  npy_intp dims[1] = {n};
  return NewArray(1, dims, data);
}

OutArray NewVector(const Eigen::VectorXd& v) { return NewVector(v.data(), static_cast<long>(v.size())); }

OutArray NewMatrix(const Eigen::MatrixXd& m) {
  const long r = m.rows(), c = m.cols();
  double* buf = nullptr;
  npy_intp dims[2] = {r, c};
  OutArray out = NewArray(2, dims, &buf);
  if (r * c > 0)
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(buf, r, c) = m;
  return out;
}

}  // namespace lvi::python

NB_MODULE(_lvictl, m) {
  namespace nb = nanobind;
  m.doc() = "lvictl's C++ core (model, QP solvers, schemes, simulator, message authentication); "
            "import lvictl, not this module.";
  lvi::python::InitNumpy();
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
