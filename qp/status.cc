#include "qp/status.h"

#include <cstring>
#include <initializer_list>

namespace lvi::qp {

const char* ToString(Status status) {
  switch (status) {
    case Status::kSolved: return "solved";
    case Status::kInaccurate: return "inaccurate";
    case Status::kInfeasible: return "infeasible";
    case Status::kMaxIterations: return "max_iterations";
    case Status::kInvalidInput: return "invalid_input";
    case Status::kUnbounded: return "unbounded";
  }
  return "unknown";
}

Status StatusFromResidual(double residual, double tolerance, double inaccurate_tolerance) {
  if (tolerance > 0.0 && residual <= tolerance) return Status::kSolved;
  return residual <= inaccurate_tolerance ? Status::kInaccurate : Status::kMaxIterations;
}

const char* ToString(Method method) {
  switch (method) {
    case Method::kActiveSet: return "active_set";
    case Method::kNetwork: return "network";
    case Method::kProjection: return "projection";
  }
  return "unknown";
}

bool ParseMethod(const char* name, Method* method, const char** error) {
  for (Method m : {Method::kActiveSet, Method::kProjection, Method::kNetwork}) {
    if (std::strcmp(name, ToString(m)) == 0) {
      *method = m;
      return true;
    }
  }
  *error = std::strcmp(name, "discrete") == 0
               ? "method \"discrete\" was renamed: use \"active_set\" (the default; the paper's "
                 "discrete-time method is \"projection\")"
               : "expected \"active_set\", \"projection\" or \"network\"";
  return false;
}

}  // namespace lvi::qp
