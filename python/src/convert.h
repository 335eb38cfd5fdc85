#pragma once
// NumPy <-> Eigen for the bindings, and the Python exceptions they raise.
//
// Inputs are nanobind ndarrays of float64 (nanobind converts other dtypes and array-likes that
// export a buffer; a list or a wrong type is a TypeError from nanobind itself). Shapes are
// checked here and give ValueError with one line naming the argument ("q: expected shape (6,),
// got (7,)"). Any strides are accepted (views need no copy on the Python side); the values are
// copied into the caller's pre-sized Eigen storage, which the C++ cores take by reference.
// Outputs are new C-contiguous float64 arrays that own their memory.
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

namespace lvi::python {

namespace nb = nanobind;

using InArray = nb::ndarray<const double, nb::device::cpu>;

// A new NumPy array (float64, C order) made by numpy.empty and filled through the buffer
// protocol: about three times cheaper per call than nanobind's ndarray export (measured with
// bench/python). Appears as numpy.ndarray in signatures and stubs.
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

// Copies a 1-D array of exactly n entries (n < 0: any length) into out (resized only when its
// size differs). Throws std::invalid_argument "what: expected shape (n,), got (...)".
void ToVector(const InArray& a, long n, const char* what, Eigen::VectorXd& out);
// Copies a 2-D array of exactly rows x cols (negative: any) into out. Throws like ToVector.
void ToMatrix(const InArray& a, long rows, long cols, const char* what, Eigen::MatrixXd& out);

OutArray NewVector(const double* data, long n);
OutArray NewVector(const Eigen::VectorXd& v);
OutArray NewMatrix(const Eigen::MatrixXd& m);

}  // namespace lvi::python

namespace nanobind::detail {
template <>
struct type_caster<lvi::python::OutArray> {
  NB_TYPE_CASTER(lvi::python::OutArray, const_name("numpy.ndarray"))
  bool from_python(handle, uint8_t, cleanup_list*) noexcept { return false; }
  static handle from_cpp(const lvi::python::OutArray& v, rv_policy, cleanup_list*) noexcept {
    return v.obj.inc_ref();
  }
};
}  // namespace nanobind::detail
