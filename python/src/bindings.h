#pragma once
// The parts of the module, one function each (module.cc calls them in this order).
#include <nanobind/nanobind.h>

namespace lvi::python {
void BindModel(nanobind::module_& m);    // Model (bind_model.cc)
void BindQp(nanobind::module_& m);       // QpSolver, QpResult, solve_qp (bind_qp.cc: the only file
                                         // that touches the QP solver's API)
void BindControl(nanobind::module_& m);  // Scenario, scheme_qp, simulate (bind_control.cc)
void BindAuth(nanobind::module_& m);     // sign, verify (bind_auth.cc)
}  // namespace lvi::python
