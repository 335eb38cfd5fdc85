// The cost of a call's dispatch alone, for bench/python/dispatch_bench.sh (docs/dev/PYTHON.md):
// functions that do nothing with their arguments and return None, bound three ways.
//   nb_args10   nanobind, QpSolver.solve's / solve_qp's shape: ten named parameters, four with
//               defaults (nanobind's general dispatcher: more than its simple path's eight)
//   nb_args6    nanobind, six positional parameters (its simple path)
//   fast_args10 CPython's METH_FASTCALL | METH_KEYWORDS: the arguments as a C array, no parsing
// Not part of the CMake tree (built on demand by the script; nothing in CI).
#include <Python.h>
#include <nanobind/nanobind.h>

namespace nb = nanobind;

namespace {

PyObject* FastArgs10(PyObject*, PyObject* const* args, Py_ssize_t nargsf, PyObject* kwnames) {
  const Py_ssize_t n = PyVectorcall_NARGS(nargsf);
  if (n < 6 || n > 10 || (kwnames != nullptr && PyTuple_GET_SIZE(kwnames) != 0)) {
    PyErr_SetString(PyExc_TypeError, "fast_args10: 6 to 10 positional arguments");
    return nullptr;
  }
  (void)args;
  Py_RETURN_NONE;
}

PyMethodDef kFastDef = {"fast_args10", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(FastArgs10)),
                        METH_FASTCALL | METH_KEYWORDS, "Does nothing (METH_FASTCALL | METH_KEYWORDS)."};

}  // namespace

NB_MODULE(dispatch_bench, m) {
  m.def("nb_args10", [](nb::handle, nb::handle, nb::handle, nb::handle, nb::handle, nb::handle, nb::handle,
                        nb::handle, nb::handle, nb::handle) {},
        nb::arg("W"), nb::arg("b"), nb::arg("J"), nb::arg("d"), nb::arg("lower"), nb::arg("upper"),
        nb::arg("A").none() = nb::none(), nb::arg("a_lower").none() = nb::none(),
        nb::arg("a_upper").none() = nb::none(), nb::arg("method").none() = nb::none());
  m.def("nb_args6", [](nb::handle, nb::handle, nb::handle, nb::handle, nb::handle, nb::handle) {});
  PyObject* f = PyCFunction_NewEx(&kFastDef, nullptr, nullptr);
  if (f == nullptr) throw nb::python_error();
  m.attr("fast_args10") = nb::steal(f);
}
