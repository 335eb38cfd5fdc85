#pragma once
// URDF text as the model tests' own oracles read it (tinyxml2, no model code): a "x y z"
// attribute and an <origin> element. Shared by panda_test.cc and prismatic_test.cc.
#include <sstream>

#include <Eigen/Geometry>
#include <tinyxml2.h>

namespace lvi::model::ref {

// "x y z" as a vector; `fallback` when the attribute is absent.
inline Eigen::Vector3d Triple(const char* text, const Eigen::Vector3d& fallback) {
  if (text == nullptr) return fallback;
  std::istringstream in(text);
  Eigen::Vector3d v;
  in >> v.x() >> v.y() >> v.z();
  return v;
}

// The <origin xyz rpy> child of `parent` (identity when absent); URDF: R = Rz(yaw) Ry(pitch) Rx(roll).
inline Eigen::Isometry3d Origin(const tinyxml2::XMLElement* parent) {
  using Eigen::Vector3d;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const tinyxml2::XMLElement* o = parent ? parent->FirstChildElement("origin") : nullptr;
  if (o == nullptr) return X;
  const Vector3d xyz = Triple(o->Attribute("xyz"), Vector3d::Zero());
  const Vector3d rpy = Triple(o->Attribute("rpy"), Vector3d::Zero());
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = xyz;
  return X;
}

}  // namespace lvi::model::ref
