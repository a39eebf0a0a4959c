// The command line of every Meridian binary: CLI11 parses, and the exit codes are the ones the READMEs
// give. --help and --version print and exit 0; a bad command line (an unknown option, a value that does
// not convert or is out of range, a missing required option or subcommand) prints CLI11's message naming
// the option and exits 2, never CLI11's own codes (104-109), so that a supervisor or a script can tell a
// usage error from a run that failed.
#pragma once
#include <CLI/CLI.hpp>

namespace meridian::node {

inline constexpr int kExitUsage = 2;

/// Parses argv into app. Returns -1 to go on, else the code to exit with (0 after --help, kExitUsage on a
/// bad command line, the message printed to stderr).
inline int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == static_cast<int>(CLI::ExitCodes::Success) ? 0 : kExitUsage;
  }
  return -1;
}

}  // namespace meridian::node
