#pragma once
// What bind_control.cc needs from bind_qp.cc (the one file that knows the QP solver's API).
#include <string>

#include "controller/control/scenario.h"

namespace lvi::python {
// The scenario's [solver] method by its Python name ("active_set", "projection", "network").
std::string ScenarioSolverMethod(const control::Scenario& s);
// Throws std::invalid_argument for an unknown name.
void SetScenarioSolverMethod(control::Scenario& s, const std::string& method);
}  // namespace lvi::python
