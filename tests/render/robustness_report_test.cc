// render/plots/robustness_report.py on a small made-up campaign: the report
// and its figures, as PNG (linked from the report) and, with --format, as
// PDF (fonts embedded) and SVG (well-formed XML), with an axis unit taken
// from results.schema.json.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "formation/render/image.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kLaws = {"first_order/published", "first_order/lyapunov", "second_order/published",
                                        "second_order/mapped", "desai"};

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int Shell(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// One sweep folder: sweep.json and results.csv, one run per law and value
// (or value pair), passing when the value index is below `pass_below`.
void WriteSweep(const fs::path& dir, const std::vector<std::pair<std::string, std::vector<std::string>>>& axes) {
  fs::create_directories(dir);
  nlohmann::json sweep;
  sweep["axes"] = nlohmann::json::array();
  for (const auto& [name, labels] : axes) sweep["axes"].push_back({{"name", name}, {"labels", labels}});
  sweep["axes"].push_back({{"name", "law"}, {"labels", kLaws}});
  sweep["criteria"] = {{"after", 10.0}, {"band", {{"l", 0.05}, {"psi", 0.1}}}, {"max_error", 2.0}, {"min_separation", 0.12}};
  sweep["base"] = "worlds/bullet/robustness_base.yaml";
  sweep["repetitions"] = 1;
  std::ofstream csv(dir / "results.csv");
  csv << "id,law,pass,failure";
  for (const auto& [name, labels] : axes) csv << "," << name;
  csv << ",r2.settling_time,r2.wheel0.slip_ratio.mean_abs\n";
  int runs = 0;
  const std::vector<std::string>& a = axes[0].second;
  const std::vector<std::string> b = axes.size() > 1 ? axes[1].second : std::vector<std::string>{""};
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      for (std::size_t k = 0; k < kLaws.size(); ++k) {
        const bool pass = i + k < a.size();
        csv << runs << "," << kLaws[k] << "," << (pass ? "true" : "false") << "," << (pass ? "" : "band") << "," << a[i];
        if (axes.size() > 1) csv << "," << b[j];
        csv << ",3.0," << 0.01 * static_cast<double>(i + 1) << "\n";
        ++runs;
      }
  sweep["runs"] = runs;
  std::ofstream(dir / "sweep.json") << sweep.dump();
}

TEST(RobustnessReport, FiguresComeAsPngPdfAndSvg) {
  if (Shell("/usr/bin/python3 -c 'import matplotlib'") != 0) GTEST_SKIP() << "python3-matplotlib not installed";
  const fs::path dir = fs::temp_directory_path() / "formation_robustness_report_test";
  fs::remove_all(dir);
  const fs::path runs = dir / "runs";
  WriteSweep(runs / "friction", {{"friction", {"1.0", "0.5", "0.2", "0.1"}}});
  for (const char* axis : {"noise", "latency", "dropout", "payload", "disturbance"})
    WriteSweep(runs / axis, {{axis, {"0", "1", "2"}}});
  WriteSweep(runs / "friction_latency", {{"friction", {"1.0", "0.2"}}, {"latency", {"0", "0.1"}}});
  std::ofstream(runs / "latency" / "results.schema.json")
      << R"({"fields": [{"name": "latency", "type": "number", "unit": "ms"}], "missingValues": [""]})";
  const std::string script = std::string(FORMATION_SOURCE_DIR) + "/render/plots/robustness_report.py";
  const std::string command = "/usr/bin/python3 '" + script + "' --runs '" + runs.string() + "' --md '" +
                              (dir / "ROBUSTNESS.md").string() + "' --images '" + (dir / "images").string() + "'";
  ASSERT_EQ(Shell(command + " --format png,pdf,svg"), 0) << command;
  const std::string md = Slurp(dir / "ROBUSTNESS.md");
  EXPECT_NE(md.find("](images/curve_friction.png)"), std::string::npos);
  for (const std::string name : {"curve_friction", "curve_noise", "curve_latency", "curve_dropout", "curve_payload",
                                 "curve_disturbance", "curve_slip", "heatmap_friction_latency"}) {
    const fs::path base = dir / "images" / name;
    EXPECT_GT(ReadPng(base.string() + ".png").width, 500) << name;
    const std::string pdf = Slurp(base.string() + ".pdf");
    EXPECT_EQ(pdf.substr(0, 5), "%PDF-") << name;
    EXPECT_NE(pdf.find("/FontFile2"), std::string::npos) << name << ": fonts not embedded";
    EXPECT_EQ(Shell("/usr/bin/python3 -c 'import xml.etree.ElementTree as E, sys; "
                    "assert E.parse(sys.argv[1]).getroot().tag.endswith(\"svg\")' '" +
                    base.string() + ".svg'"),
              0)
        << name << ".svg is not well-formed SVG";
    EXPECT_FALSE(fs::exists(base.string() + ".svg.tmp.svg")) << name;
  }
  // The latency axis in the unit its schema gives.
  EXPECT_NE(md.find("values in ms"), std::string::npos);
  EXPECT_NE(Shell(command + " --format gif"), 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formation::render
