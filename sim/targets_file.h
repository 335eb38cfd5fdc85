#pragma once
// Target lists (lvi_sim --targets, lvi_target --from-file): one target per line,
//   t_s, x, y, z [, max_speed, max_acceleration [, rx, ry, rz]]   (4, 6 or 9 numbers)
// t_s: s of task time when lvi_sim submits it (lvi_target --from-file ignores it and sends each
// after the last was reached); x, y, z: m, base frame; max_speed (m/s), max_acceleration
// (m/s^2): optional, 0 or absent = the scenario's [targets] defaults; rx, ry, rz: optional, the
// target rotation vector (rad, base frame; orientation and pose tasks). Blank lines and lines
// starting with '#' are skipped, and so is a first line that starts with a letter (a header).
// Targets get seq 1, 2, ... in file order; times must not decrease.
// Errors: throws std::runtime_error with a one-line message naming the file and line
// ("targets.csv:3: expected 4, 6 or 9 numbers, got 2") for an unreadable file, a bad number, a
// non-finite value, a negative limit or a decreasing time.
#include <string>
#include <vector>

#include "controller/control/target.h"

namespace lvi::tools {

struct TimedTarget {
  double t = 0.0;  // s, task time
  control::Target target;
};

std::vector<TimedTarget> ReadTargetsFile(const std::string& path);
// The same from text (label names it in messages).
std::vector<TimedTarget> ParseTargets(const std::string& text, const std::string& label);

}  // namespace lvi::tools
