#pragma once
// The run-metrics views (metrics/run_metrics.h) are the wire views (lvi/message_views.h); a
// message decoded in this process (lvi_sim) is viewed with lvi::wire::ViewOf, received bytes
// through the checked readers of lvi/wire_view.h. This header only brings ViewOf into
// lvi::tools for the callers that use it unqualified.
#include "lvi/wire_view.h"
#include "metrics/run_metrics.h"

namespace lvi::tools {
using wire::ViewOf;
}  // namespace lvi::tools
