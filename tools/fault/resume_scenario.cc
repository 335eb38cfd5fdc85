// lvi_fault resume-scenario --scenario FILE --q LIST --out FILE
//   Writes a scenario that finishes FILE's line from the measured configuration LIST, the plan
//   of lvi_controller --resume (control::PlanResume, controller/control/resume.h): q0 = LIST,
//   line.start = "fk", line.delta = end - fk(LIST), duration scaled by the remaining length (at
//   least 1 s). Prints {"q", "start", "end", "remaining_m", "original_length_m", "duration"}.
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "common/cli/parse_list.h"
#include "controller/control/resume.h"
#include "controller/control/scenario.h"
#include "tools/fault/fault_common.h"

namespace lvi::tools::fault {
namespace {

struct ResumeOptions {
  std::string scenario, q, out;
};

// The original file with q0, duration, name, urdf and [line] replaced.
void WriteScenario(const std::string& path, const std::string& out_path,
                   const std::vector<double>& qv, const control::Scenario& original,
                   const control::Scenario& r) {
  toml::table t = toml::parse_file(path);
  toml::array q0;
  for (double x : qv) q0.push_back(x);
  t.insert_or_assign("q0", q0);
  t.insert_or_assign("duration", r.duration);
  t.insert_or_assign("name", r.name);
  t.insert_or_assign("urdf", original.urdf);  // absolute: the new file may live elsewhere
  toml::table line;
  line.insert_or_assign("start", "fk");
  line.insert_or_assign("delta", toml::array{r.line_delta.x(), r.line_delta.y(), r.line_delta.z()});
  t.insert_or_assign("line", line);
  std::ofstream f(out_path);
  if (!f) throw std::runtime_error("--out: cannot write \"" + out_path + "\"");
  f << t << "\n";
  f.close();
  if (!f) throw std::runtime_error("--out: error writing \"" + out_path + "\"");
}

int RunResumeScenario(const ResumeOptions& o) {
  const control::Scenario sc = control::LoadScenarioFile(o.scenario);
  const model::Model m = control::LoadScenarioModel(sc);
  const std::vector<double> qv = cli::ParseList(o.q, "--q");
  const Eigen::VectorXd q =
      Eigen::Map<const Eigen::VectorXd>(qv.data(), static_cast<Eigen::Index>(qv.size()));
  const control::ResumePlan plan = control::PlanResume(m, sc, q);
  WriteScenario(o.scenario, o.out, qv, sc, plan.scenario);
  const Eigen::Vector3d& p = plan.start;
  const Eigen::Vector3d& end = plan.end;
  std::cout << nlohmann::json{{"q", qv},
                              {"start", {p.x(), p.y(), p.z()}},
                              {"end", {end.x(), end.y(), end.z()}},
                              {"remaining_m", plan.remaining_m},
                              {"original_length_m", plan.original_length_m},
                              {"duration", plan.scenario.duration}}
                   .dump()
            << std::endl;
  return 0;
}

}  // namespace

Subcommand AddResumeScenario(CLI::App& app, CommonOptions& /*c*/) {
  auto o = std::make_shared<ResumeOptions>();
  CLI::App* s = app.add_subcommand("resume-scenario", "a scenario finishing a line from a measured q");
  s->add_option("--scenario", o->scenario, "original scenario")->required();
  s->add_option("--q", o->q, "measured q, comma-separated")->required();
  s->add_option("--out", o->out, "scenario to write")->required();
  return {s, [o] { return RunResumeScenario(*o); }};
}

}  // namespace lvi::tools::fault
