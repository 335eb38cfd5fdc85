// The one way every lvictl binary turns its command line and its errors into exit codes:
//   0  success, or --help (help text on stdout);
//   2  a usage error (CLI11's parse error) or any bad input found while starting or running
//      (a std::exception escaping the body): exactly one line "NAME: WHAT" on stderr;
//   other codes only as the body returns them (the controller's 3: the plant went missing).
// A parse error's line ends with " (see --help)".
//
//   int main(int argc, char** argv) {
//     CLI::App app{"what it does", "lvi_tool"};
//     ... add options ...
//     return lvi::cli::RunMain(app, argc, argv, [&] { ...; return 0; });
//   }
#pragma once

#include <exception>
#include <iostream>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

namespace lvi::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;

// One line on stderr, "NAME: WHAT" (WHAT's own newlines folded), and kExitUsage.
inline int Fail(const std::string& name, const std::string& what) {
  std::string line = what;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::cerr << name << ": " << line << std::endl;
  return kExitUsage;
}

// Runs body() (returning the exit code) and maps what escapes it, for a binary that parses its
// own command line inside body (e.g. through a library's ParseCommandLine).
template <class Body>
int Guard(const std::string& name, Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return kExitOk;  // help or version, already printed by the parser
    return Fail(name, std::string(e.what()) + " (see --help)");
  } catch (const std::exception& e) {
    return Fail(name, e.what());
  }
}

// Parses argc/argv into app, then runs body(); --help prints app's help on stdout and returns 0.
template <class Body>
int RunMain(CLI::App& app, int argc, char** argv, Body&& body) {
  const std::string name = app.get_name().empty() ? std::string("lvictl") : app.get_name();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    return Fail(name, std::string(e.what()) + " (see --help)");
  }
  return Guard(name, std::forward<Body>(body));
}

}  // namespace lvi::cli
