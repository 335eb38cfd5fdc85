#include "model/urdf_extras.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <tinyxml2.h>

namespace lvi::model {
namespace {

constexpr const char* kDrakeUri = "http://drake.mit.edu";
constexpr const char* kLvictlUri = "https://github.com/lvictl/lvictl";

// Prefix bound to `uri` on the root element, or `fallback` if none is declared.
std::string PrefixFor(const tinyxml2::XMLElement* root, const char* uri, const char* fallback) {
  for (const tinyxml2::XMLAttribute* a = root->FirstAttribute(); a != nullptr; a = a->Next()) {
    const char* name = a->Name();
    if (std::strncmp(name, "xmlns:", 6) == 0 && std::strcmp(a->Value(), uri) == 0) {
      return std::string(name + 6);
    }
  }
  return fallback;
}

// Reads a finite double attribute; returns false if the attribute is absent.
bool ReadDouble(const tinyxml2::XMLElement* e, const char* attr, const std::string& where,
                double* out) {
  const char* text = e->Attribute(attr);
  if (text == nullptr) return false;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  while (end != nullptr && *end != '\0' && std::isspace(static_cast<unsigned char>(*end))) ++end;
  if (end == text || end == nullptr || *end != '\0' || !std::isfinite(v)) {
    throw ModelError(where + ": expected a finite number for " + attr + ", got \"" + text + "\"");
  }
  *out = v;
  return true;
}

double ReadElementText(const tinyxml2::XMLElement* e, const std::string& where) {
  const char* text = e->GetText();
  if (text == nullptr) throw ModelError(where + ": expected a number, got nothing");
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  while (end != nullptr && *end != '\0' && std::isspace(static_cast<unsigned char>(*end))) ++end;
  if (end == text || end == nullptr || *end != '\0' || !std::isfinite(v)) {
    throw ModelError(where + ": expected a finite number, got \"" + std::string(text) + "\"");
  }
  return v;
}

int JointIndex(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

bool HasJoint(const tinyxml2::XMLElement* robot, const char* name) {
  for (const tinyxml2::XMLElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* n = j->Attribute("name");
    if (n != nullptr && std::string(n) == name) return true;
  }
  return false;
}

}  // namespace

UrdfExtras ReadUrdfExtras(const std::string& xml, const std::vector<std::string>& joint_names) {
  const int n = static_cast<int>(joint_names.size());
  UrdfExtras out;
  out.actuators.assign(joint_names.size(), Actuator{});
  out.has_actuator.assign(joint_names.size(), false);
  out.qdd_max = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());

  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    throw ModelError(std::string("malformed URDF XML: ") + doc.ErrorStr());
  }
  const tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) throw ModelError("malformed URDF: expected a <robot> root element");

  const std::string drake = PrefixFor(robot, kDrakeUri, "drake") + ":";
  const std::string lvictl = PrefixFor(robot, kLvictlUri, "lvictl") + ":";

  // Acceleration limits inside <joint>.
  for (const tinyxml2::XMLElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    if (name == nullptr) continue;  // urdfdom has already rejected this
    const int i = JointIndex(joint_names, name);
    const tinyxml2::XMLElement* lim = j->FirstChildElement((lvictl + "limits").c_str());
    if (lim == nullptr) continue;
    const std::string where = std::string("joint ") + name + " <" + lvictl + "limits>";
    double a = 0.0;
    if (!ReadDouble(lim, "acceleration", where, &a)) continue;
    if (!(a > 0.0)) {
      throw ModelError(where + ": expected acceleration > 0, got " + std::to_string(a));
    }
    if (i >= 0) out.qdd_max[i] = a;
  }

  // Transmissions.
  for (const tinyxml2::XMLElement* t = robot->FirstChildElement("transmission"); t != nullptr;
       t = t->NextSiblingElement("transmission")) {
    const char* tname_c = t->Attribute("name");
    const std::string tname = tname_c != nullptr ? tname_c : "(unnamed)";
    const std::string where = "transmission " + tname;
    const tinyxml2::XMLElement* tj = t->FirstChildElement("joint");
    const tinyxml2::XMLElement* act = t->FirstChildElement("actuator");
    if (tj == nullptr || act == nullptr) continue;  // not a simple transmission; ignore
    const char* jname = tj->Attribute("name");
    if (jname == nullptr) throw ModelError(where + ": <joint> has no name");
    const int i = JointIndex(joint_names, jname);
    if (i < 0) {
      if (!HasJoint(robot, jname)) {
        throw ModelError(where + ": names joint \"" + std::string(jname) +
                         "\", which the URDF does not have");
      }
      out.notes.push_back(where + " on joint " + jname +
                          " ignored: the joint does not move (fixed)");
      continue;
    }
    if (out.has_actuator[i]) {
      throw ModelError(where + ": joint " + std::string(jname) + " already has a transmission");
    }
    Actuator a;
    if (const auto* e = act->FirstChildElement((drake + "rotor_inertia").c_str())) {
      ReadDouble(e, "value", where + " rotor_inertia", &a.rotor_inertia);
    }
    bool have_gear = false;
    if (const auto* e = act->FirstChildElement((drake + "gear_ratio").c_str())) {
      have_gear = ReadDouble(e, "value", where + " gear_ratio", &a.gear_ratio);
    }
    if (!have_gear) {
      if (const auto* e = act->FirstChildElement("mechanicalReduction")) {
        a.gear_ratio = ReadElementText(e, where + " mechanicalReduction");
      }
    }
    if (const auto* e = act->FirstChildElement((lvictl + "viscous_friction").c_str())) {
      ReadDouble(e, "value", where + " viscous_friction", &a.viscous);
    }
    if (const auto* e = act->FirstChildElement((lvictl + "coulomb_friction").c_str())) {
      ReadDouble(e, "positive", where + " coulomb_friction", &a.coulomb_pos);
      ReadDouble(e, "negative", where + " coulomb_friction", &a.coulomb_neg);
    }
    if (a.rotor_inertia < 0.0) {
      throw ModelError(where + ": expected rotor_inertia >= 0, got " + std::to_string(a.rotor_inertia));
    }
    if (a.gear_ratio == 0.0) throw ModelError(where + ": expected a non-zero gear_ratio, got 0");
    if (a.viscous < 0.0) {
      throw ModelError(where + ": expected viscous_friction >= 0, got " + std::to_string(a.viscous));
    }
    if (a.coulomb_pos < 0.0 || a.coulomb_neg > 0.0) {
      throw ModelError(where + ": expected coulomb_friction positive >= 0 and negative <= 0, got " +
                       std::to_string(a.coulomb_pos) + " and " + std::to_string(a.coulomb_neg));
    }
    out.actuators[i] = a;
    out.has_actuator[i] = true;
  }
  return out;
}

}  // namespace lvi::model
