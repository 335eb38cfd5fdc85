// lvi_fault snapshot [--timeout S]
//   Waits for one state and prints its q as a comma-separated list.
#include <cstdio>
#include <memory>

#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

int RunSnapshot(const CommonOptions& c, double timeout) {
  std::optional<lcm::LCM> slot;
  lcm::LCM& lcm = OpenLcm(slot, c.url);
  StateListener states(lcm, c.state_ch);
  states.WaitFirst(timeout, "no state on " + c.state_ch + " within the timeout");
  const std::vector<double>& q = states.last().q;
  for (std::size_t i = 0; i < q.size(); ++i) std::printf(i ? ",%.17g" : "%.17g", q[i]);
  std::printf("\n");
  return 0;
}

}  // namespace

Subcommand AddSnapshot(CLI::App& app, CommonOptions& c) {
  auto timeout = std::make_shared<double>(5.0);
  CLI::App* s = app.add_subcommand("snapshot", "print one state's q");
  AddCommonOptions(s, c, true);
  s->add_option("--timeout", *timeout, "s")->capture_default_str();
  return {s, [&c, timeout] { return RunSnapshot(c, *timeout); }};
}

}  // namespace lvi::tools::fault
