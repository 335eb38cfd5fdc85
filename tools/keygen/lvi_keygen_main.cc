// lvi_keygen FILE: writes a new 32-byte random key (libsodium's CSPRNG) to FILE with mode 0600,
// for --key-file of lvi_plant, lvi_controller and lvi_logger (docs/SECURITY.md). FILE must not
// exist. --check FILE instead verifies that FILE is a usable key (size and permissions) and
// prints nothing on success. Any error: one line on stderr, exit status 2.
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "common/cli/run_main.h"

#include "lvi/wire_auth.h"

int main(int argc, char** argv) {
  CLI::App app{
      "lvi_keygen: make a message-authentication key for lvi_plant, lvi_controller and lvi_logger "
      "(32 random bytes, mode 0600; the file must not exist yet)",
      "lvi_keygen"};
  std::string path;
  bool check = false;
  app.add_option("file", path, "key file to create")->required();
  app.add_flag("--check", check, "only check that FILE is a usable key file (size, mode)");
  return lvi::cli::RunMain(app, argc, argv, [&] {
    if (check) {
      (void)lvi::wire::LoadKeyFile(path);
    } else {
      lvi::wire::WriteNewKeyFile(path);
      std::cerr << "lvi_keygen: wrote a new key to " << path << " (mode 0600)" << std::endl;
    }
    return 0;
  });
}
