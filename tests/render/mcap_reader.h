// Runs the independent MCAP reader (tests/mcap/check_mcap.mjs: @mcap/core,
// the reference TypeScript library, under node) on a file and returns what
// it found. scripts/setup.sh installs node and the pinned packages.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formation/render/video_writer.h"  // FindProgram

namespace formation::render::testing {

struct ReaderRun {
  int exit_code = -1;
  std::string output;
  nlohmann::json found;  // the reader's report when exit_code == 0
};

inline ReaderRun ReadMcapWithReference(const std::string& file, const std::vector<std::string>& args = {}) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(FORMATION_SOURCE_DIR) / "tests" / "mcap";
  ReaderRun run;
  const std::string node = FindProgram("node");
  if (node.empty() || !fs::is_directory(dir / "node_modules" / "@mcap" / "core")) {
    ADD_FAILURE() << "the MCAP reader needs node and tests/mcap/node_modules: run scripts/setup.sh (installs "
                     "nodejs and runs npm ci in tests/mcap)";
    return run;
  }
  std::string command = "'" + node + "' '" + (dir / "check_mcap.mjs").string() + "' '" + file + "'";
  for (const std::string& a : args) command += " '" + a + "'";
  command += " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  char buffer[1 << 16];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) run.output.append(buffer, n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (run.exit_code == 0) run.found = nlohmann::json::parse(run.output);
  return run;
}

}  // namespace formation::render::testing
