#include "common/paths/paths.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace lvi::paths {
namespace {

namespace fs = std::filesystem;

bool IsDataDir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "models", ec) && fs::is_directory(dir / "scenarios", ec);
}

std::string Canonical(const fs::path& p) {
  std::error_code ec;
  const fs::path c = fs::canonical(p, ec);
  return ec ? p.lexically_normal().string() : c.string();
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.parent_path().string();
}

}  // namespace

std::string FindDataDir(const char* env_value, const std::string& exe_dir) {
  if (env_value != nullptr && *env_value != '\0') {
    return IsDataDir(env_value) ? Canonical(env_value) : std::string();
  }
  if (exe_dir.empty()) return "";
  for (fs::path a = fs::path(exe_dir); !a.empty(); a = a.parent_path()) {
    const fs::path candidate = a / "share" / "lvictl";
    if (IsDataDir(candidate)) return Canonical(candidate);
    if (a == a.parent_path()) break;  // the root
  }
  return "";
}

const std::string& DataDir() {
  static const std::string dir = FindDataDir(std::getenv("LVI_DATA_DIR"), ExecutableDir());
  return dir;
}

std::string DefaultUrdf() {
  const std::string rel = "models/puma560/puma560.urdf";
  return DataDir().empty() ? rel : (fs::path(DataDir()) / rel).string();
}

std::string ResolveData(const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute() || Exists(p) || DataDir().empty()) return path;
  const fs::path in_data = fs::path(DataDir()) / p;
  return Exists(in_data) ? in_data.lexically_normal().string() : path;
}

std::string ResolveScenario(const std::string& name_or_path) {
  const fs::path p(name_or_path);
  if (p.is_absolute() || Exists(p)) return name_or_path;
  if (!DataDir().empty() && !p.has_parent_path() && !name_or_path.empty()) {
    const fs::path dir = fs::path(DataDir()) / "scenarios";
    if (Exists(dir / p)) return (dir / p).string();
    fs::path with_ext = dir / p;
    with_ext += ".toml";
    if (Exists(with_ext)) return with_ext.string();
  }
  return ResolveData(name_or_path);
}

}  // namespace lvi::paths
