#pragma once
/// \file cli.h
/// \brief The batch CLI `stsculpt` as a library, so tests run it without spawning processes.
///
/// Contract (proto/cli.md): human-readable text on `out`, or with `--json` exactly the
/// JSON the corresponding REST route returns; progress on `err`. Exit code 0 on success, 2 for
/// usage errors, 1 for anything else, with a message naming the file and the problem.

#include <ostream>
#include <string>
#include <vector>

namespace stsculpt::cli {

enum ExitCode : int { exit_ok = 0, exit_failure = 1, exit_usage = 2 };

/// Runs `stsculpt ARGS...` (args excludes the program name).
int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

/// The usage text printed by `stsculpt --help`.
std::string usage();

} // namespace stsculpt::cli
