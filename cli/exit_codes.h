// The exit codes of every `formation` subcommand (README, "Exit codes").
#pragma once

#include <stdexcept>

namespace formation {

enum ExitCode : int {
  kExitOk = 0,           // done
  kExitFailed = 1,       // could not do it: a bad input file, a file that cannot be written, a busy folder, ...
  kExitUsage = 2,        // the command line is wrong (unknown command or option, a value out of range)
  kExitDiverged = 3,     // run: the run diverged or a robot tipped over; it stopped there, its outputs are written
  kExitNeverSensed = 4,  // run: some follower never received a usable sample; the outputs are written
  // 128 + N: interrupted by signal N (sweep: finished runs are kept)
};

// A mistake on the command line: reported as "formation: error: ..." with kExitUsage.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace formation
