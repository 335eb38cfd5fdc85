#pragma once
// The one conversion of each decoded lvi message to the run-metrics view (tools/logger/
// run_metrics.h): used by the logger's LCM adapter (logger.cc) and by the in-process simulator
// (sim/sim_runner.cc). Translation only: no checks (CheckState / CheckCommand /
// CheckStatus do those), no allocation, never throws.
//
// A view points into the message it was made from (arrays, strings): it is valid while that
// message lives and is not modified.

#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "metrics/run_metrics.h"

namespace lvi::tools {

StateView ViewOf(const lvi::joint_state_t& m) noexcept;
CommandView ViewOf(const lvi::joint_command_t& m) noexcept;
StatusView ViewOf(const lvi::control_status_t& m) noexcept;

}  // namespace lvi::tools
