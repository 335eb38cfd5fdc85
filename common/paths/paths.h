#pragma once
// Where the binaries find their data (models/, scenarios/, config/): relative to the running
// executable, never a path of the build machine compiled in.
//
// The data directory is the first of
//   1. $LVI_DATA_DIR, when set and non-empty (it must hold models/ and scenarios/);
//   2. <a>/share/lvictl for the executable's directory and each of its ancestors <a>: the
//      installed layout (<prefix>/bin/lvi_x -> <prefix>/share/lvictl) and the build tree's
//      (CMake makes <build>/share/lvictl a link to the source tree, so build/tools/x/lvi_x finds it).
// A directory counts when it holds both models/ and scenarios/. The result is canonical
// (links resolved), or "" when none is found.
//
// Errors: none thrown; a missing data directory leaves paths relative to the working directory,
// and the file that then fails to open is named by whoever opens it.

#include <string>

namespace lvi::paths {

// The data directory (see above), looked up once per process; "" when none.
const std::string& DataDir();

// The lookup itself, for tests: env_value as $LVI_DATA_DIR (nullptr = unset), exe_dir as the
// executable's directory.
std::string FindDataDir(const char* env_value, const std::string& exe_dir);

// The PUMA560 URDF every binary defaults to: <data>/models/puma560/puma560.urdf
// ("models/puma560/puma560.urdf", relative to the working directory, without a data directory).
std::string DefaultUrdf();

// A data file named relative to the data directory ("models/puma560/puma560.urdf"): path itself
// when absolute or when it exists from the working directory, else <data>/path when that exists,
// else path unchanged.
std::string ResolveData(const std::string& path);

// A scenario argument: an existing file as given; a bare name ("paper", "paper.toml") as
// <data>/scenarios/<name>[.toml]; a relative path as ResolveData does; else unchanged.
std::string ResolveScenario(const std::string& name_or_path);

}  // namespace lvi::paths
