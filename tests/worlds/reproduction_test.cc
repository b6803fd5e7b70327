// `formation reproduce` judges the twins of worlds/paper/twins/ with their
// paper simulation's claims: simulation 1's robust twin with adaptation on
// and off (the cheapest twins; this program has no Bullet engine), and the
// survival table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "formation/worlds/reproduction.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// The report's rows of `label` (the variant column), as "claim | verdict | converged at".
std::vector<std::string> Rows(const std::string& report, const std::string& label) {
  std::vector<std::string> rows;
  std::istringstream in(report);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    for (std::size_t at = 1, bar; (bar = line.find(" |", at)) != std::string::npos; at = bar + 2)
      cells.push_back(line.substr(at + 1, bar - at - 1));
    if (line.rfind("| ", 0) == 0 && cells.size() == 6 && cells[1] == label)
      rows.push_back(cells[0] + " | " + cells[4] + " | " + cells[5]);
  }
  return rows;
}

TEST(Reproduction, JudgesSimulationOnesTwinsWithItsClaims) {
  const fs::path dir = fs::temp_directory_path() / "formation_reproduction_twins";
  fs::remove_all(dir);
  ReproductionOptions o;
  o.worlds_dir = std::string(FORMATION_SOURCE_DIR) + "/worlds/paper";
  o.out_dir = (dir / "runs").string();
  o.report_path = (dir / "REPRODUCTION.md").string();
  o.progress = false;
  o.jobs = 2;
  o.only = {"sim1_robust", "sim1_robust_off"};
  const std::string report = Reproduce(o);

  const std::vector<std::string> on = Rows(report, "sim1 robust twin, adaptation on");
  const std::vector<std::string> off = Rows(report, "sim1 robust twin, adaptation off (gamma_bar_max 1e-6)");
  ASSERT_EQ(on.size(), 5u) << report;
  ASSERT_EQ(off.size(), 5u) << report;
  const char* claims[] = {"errors -> 0 in < 1 s", "errors -> 0 (at the end)", "no overshoot",
                          "gamma_bar converges in ~20 s", "smooth command (not claimed)"};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(on[k].rfind(std::string(claims[k]) + " | ", 0), 0u) << on[k];
    EXPECT_EQ(off[k].rfind(std::string(claims[k]) + " | ", 0), 0u) << off[k];
    EXPECT_NE(on[k].find("| 1e-3 s (noisy sensor, seed 1; not studied)"), std::string::npos) << on[k];
  }
  // Held at 0, gamma_bar stays away from gamma_bar* = (-10, 0).
  EXPECT_EQ(off[3], "gamma_bar converges in ~20 s | fails: not converged | 1e-3 s (noisy sensor, seed 1; not studied)");
  // The run's world says what ran.
  std::ifstream world(dir / "runs" / "sim1_robust_off" / "world.yaml");
  std::stringstream text;
  text << world.rdbuf();
  EXPECT_NE(text.str().find("gamma_bar_max: 1e-6"), std::string::npos) << text.str();

  // The survival table: the paper world not run here, the twins' verdicts beside it.
  auto verdict = [](const std::string& row) { return row.substr(row.find(" | ") + 3, row.rfind(" | ") - row.find(" | ") - 3); };
  const std::string survival = "| gamma_bar converges in ~20 s | not run | " + verdict(on[3]) + " | " + verdict(off[3]) +
                               " | not run |";
  EXPECT_NE(report.find("## Which claims survive"), std::string::npos);
  EXPECT_NE(report.find(survival), std::string::npos) << survival << "\n" << report;
  EXPECT_EQ(report.find("Simulation 2 (paper world"), std::string::npos);  // nothing of it ran
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formation
