#pragma once
// NumPy <-> Eigen for the bindings, and the Python exceptions they raise.
//
// Inputs (InArray) are NumPy arrays of float64, read in place through NumPy's C API: an aligned
// float64 array in native byte order with any strides is taken as it is (no copy, no Python
// object made: the fast path, tried first by nanobind's no-conversion pass); other arrays and
// objects that export a buffer (int, float32, bool, big-endian, unaligned) are converted to a
// float64 copy in nanobind's conversion pass (NumPy's "safe" casts only: complex or text is a
// TypeError, as a list or any other type is). Shapes are checked here and give ValueError with
// one line naming the argument ("q: expected shape (6,), got (7,)"); the values are copied into
// the caller's pre-sized Eigen storage, which the C++ cores take by reference.
// Outputs (OutArray) are new C-contiguous float64 arrays that own their memory (PyArray_SimpleNew).
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <nanobind/nanobind.h>

namespace lvi::python {

namespace nb = nanobind;

// A read-only view of a float64 NumPy array passed in (valid for the call: the array is the
// caller's argument or a converted copy the call holds). Strides in elements.
class InArray {
 public:
  size_t ndim() const { return static_cast<size_t>(ndim_); }
  size_t shape(size_t i) const { return static_cast<size_t>(shape_[i]); }
  int64_t stride(size_t i) const { return static_cast<int64_t>(strides_[i]) / 8; }
  const double* data() const { return data_; }

 private:
  friend bool ImportArray(PyObject* obj, bool convert, InArray& out, PyObject** copy);
  int ndim_ = 0;
  const Py_ssize_t* shape_ = nullptr;    // the array's own (npy_intp)
  const Py_ssize_t* strides_ = nullptr;  // bytes, each a multiple of 8
  const double* data_ = nullptr;
};

// Fills `out` from obj as described above; false (no Python error set) when obj is not taken:
// without `convert` anything but a float64 array as it is; with it, anything NumPy cannot cast
// safely to float64 or that is neither an array nor a buffer. A converted copy is returned in
// *copy (a new reference the caller releases after the call; nullptr when obj is read in place).
bool ImportArray(PyObject* obj, bool convert, InArray& out, PyObject** copy);
// The same for nanobind's type caster: a converted copy is handed to `cleanup` (released after
// the call).
bool ImportArray(PyObject* obj, bool convert, InArray& out, nb::detail::cleanup_list* cleanup);

// Prefetch hints (no reads that could fault; nullptr entries and non-arrays skipped) for the
// arrays of one call, in two steps, so that their cache misses, when they come from outside the
// cache, overlap instead of following one another: PrefetchHeaders starts loading the object
// headers of the `count` objects at objs (reading nothing); PrefetchBlocks reads those headers
// and starts loading each array's shape block and first data line. Call PrefetchHeaders as early
// as possible and PrefetchBlocks after some other work (the headers' misses then pending behind
// it). Change nothing; any object is accepted.
void PrefetchHeaders(PyObject* const* objs, int count);
void PrefetchBlocks(PyObject* const* objs, int count);
// The same for the rest of an imported array's values (its extent from its shape and strides;
// nothing when PrefetchBlocks' first lines cover them).
void PrefetchValues(const InArray& a);

// Loads NumPy's C API; from the module's init (throws nb::python_error if NumPy is missing).
void InitNumpy();

// A new NumPy array (float64, C order, owning its memory). Appears as numpy.ndarray in
// signatures and stubs.
struct OutArray {
  nb::object obj;
};

// Thrown for a missing file; the module maps it to FileNotFoundError (module.cc).
class FileMissing : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "(6,)", "(3, 6)": a shape as NumPy prints it.
std::string ShapeString(const InArray& a);

// cols for a 1-D shape in CheckShape.
constexpr long kVector = -2;
// Throws std::invalid_argument "what: expected shape (rows, cols), got (...)" unless `a` has that
// shape (cols == kVector: 1-D (rows,)); a negative size is any.
// CheckShape's throw (out of line).
[[noreturn]] void ShapeError(const InArray& a, long rows, long cols, const char* what);
inline void CheckShape(const InArray& a, long rows, long cols, const char* what) {
  const bool vector = cols == kVector;
  const bool ok = a.ndim() == (vector ? 1u : 2u) && (rows < 0 || static_cast<long>(a.shape(0)) == rows) &&
                  (vector || cols < 0 || static_cast<long>(a.shape(1)) == cols);
  if (!ok) ShapeError(a, rows, cols, what);
}
// Copies a 1-D array of exactly n entries (n < 0: any length) into out (resized only when its
// size differs). Throws std::invalid_argument "what: expected shape (n,), got (...)".
void ToVector(const InArray& a, long n, const char* what, Eigen::VectorXd& out);
// Copies a 2-D array of exactly rows x cols (negative: any) into out. Throws like ToVector.
void ToMatrix(const InArray& a, long rows, long cols, const char* what, Eigen::MatrixXd& out);

OutArray NewVector(const double* data, long n);
// A new array of n values, not yet set: *data points at them (the caller fills all n).
OutArray NewVector(long n, double** data);
OutArray NewVector(const Eigen::VectorXd& v);
OutArray NewMatrix(const Eigen::MatrixXd& m);

}  // namespace lvi::python

namespace nanobind::detail {
template <>
struct type_caster<lvi::python::InArray> {
  NB_TYPE_CASTER(lvi::python::InArray, const_name("numpy.ndarray"))
  bool from_python(handle src, uint8_t flags, cleanup_list* cleanup) noexcept {
    return lvi::python::ImportArray(src.ptr(), (flags & static_cast<uint8_t>(cast_flags::convert)) != 0,
                                    value, cleanup);
  }
  static handle from_cpp(const lvi::python::InArray&, rv_policy, cleanup_list*) noexcept { return handle(); }
};
template <>
struct type_caster<lvi::python::OutArray> {
  NB_TYPE_CASTER(lvi::python::OutArray, const_name("numpy.ndarray"))
  bool from_python(handle, uint8_t, cleanup_list*) noexcept { return false; }
  static handle from_cpp(const lvi::python::OutArray& v, rv_policy, cleanup_list*) noexcept {
    return v.obj.inc_ref();
  }
};
}  // namespace nanobind::detail
