// The run plots: render/plots/plot_run.py, run by PlotRun on a run folder,
// writes non-trivial PNG figures into DIR/plots/; a missing interpreter or a
// bad log is an error with the reason.
#include "formation/render/plots.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "formation/render/image.h"
#include "formation/render/render_error.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

constexpr const char* kWorld = R"(
engine: kinematic
time_step: 0.01
duration: 3
log_rate: 50
robots:
  - name: r1
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.2, radius: 2.0}
  - name: r2
    pose: [-0.5, 0.4, 0]
    d: 0.05
    sensor: {}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
)";

class Plots : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_render_plots_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    RunOptions run;
    run.out_dir = dir_.string();
    run.progress = false;
    RunWorld(ParseWorld(kWorld, "plots.yaml"), run);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Plots, FiguresLikeThePapersAreWrittenAndNotBlank) {
  std::vector<std::string> written;
  try {
    written = PlotRun(dir_.string(), PlotOptions{});
  } catch (const RenderError& e) {
    if (std::string(e.what()).find("matplotlib") != std::string::npos) GTEST_SKIP() << e.what();
    throw;
  }
  for (const char* name : {"trajectories.png", "formation_errors.png", "formation_state.png",
                           "adaptive_parameters.png", "commands.png", "speeds.png"}) {
    const fs::path path = dir_ / "plots" / name;
    ASSERT_TRUE(fs::exists(path)) << path;
    EXPECT_NE(std::find(written.begin(), written.end(), fs::absolute(path).string()), written.end()) << path;
    const Image im = ReadPng(path.string());
    EXPECT_GE(im.width, 800) << name;
    EXPECT_GE(im.height, 500) << name;
    std::set<int> colours;
    for (std::size_t i = 0; i < im.rgb.size(); i += 3 * 97)
      colours.insert(im.rgb[i] << 16 | im.rgb[i + 1] << 8 | im.rgb[i + 2]);
    EXPECT_GT(colours.size(), 10u) << name << " looks blank";
  }
  for (const auto& e : fs::directory_iterator(dir_ / "plots")) EXPECT_NE(e.path().extension(), ".tmp");
}

TEST_F(Plots, AMissingInterpreterOrBadLogIsAnErrorWithTheReason) {
  PlotOptions o;
  o.python = "/nonexistent/python3";
  try {
    PlotRun(dir_.string(), o);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("python3-matplotlib"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "log.csv") << "t,r1.x\n0,zero\n";
  try {
    PlotRun(dir_.string(), PlotOptions{});
    FAIL();
  } catch (const RenderError& e) {
    const std::string what = e.what();
    if (what.find("matplotlib is missing") != std::string::npos) GTEST_SKIP() << what;
    EXPECT_NE(what.find("expected a number, found 'zero'"), std::string::npos) << what;
  }
  EXPECT_THROW(PlotRun((dir_ / "nowhere").string(), PlotOptions{}), RenderError);
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a Python snippet with Debian's interpreter; its exit code.
int Python(const std::string& code) {
  const std::string command = "/usr/bin/python3 -c '" + code + "' >/dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool HasMatplotlib() { return Python("import matplotlib") == 0; }

TEST_F(Plots, PaperFiguresComeAsPdfAndSvgAtAColumnsWidth) {
  if (!HasMatplotlib()) GTEST_SKIP() << "python3-matplotlib not installed";
  PlotOptions o;
  o.formats = {"png", "pdf", "svg"};
  o.size = "one-column";
  const std::vector<std::string> written = PlotRun(dir_.string(), o);
  EXPECT_EQ(written.size(), 6u * 3u);  // six figures (no wheel slip on the kinematic engine), three formats
  for (const char* name : {"trajectories", "formation_errors", "formation_state", "adaptive_parameters", "commands",
                           "speeds"}) {
    const fs::path base = dir_ / "plots" / name;
    // PDF: a PDF, its fonts embedded as TrueType (no Type 3 bitmaps).
    const std::string pdf = Slurp(base.string() + ".pdf");
    EXPECT_EQ(pdf.substr(0, 5), "%PDF-") << name;
    EXPECT_NE(pdf.find("/FontFile2"), std::string::npos) << name << ": no embedded TrueType font";
    EXPECT_EQ(pdf.find("/Type3"), std::string::npos) << name;
    // SVG: well-formed XML, 3.5 in = 252 pt wide.
    const std::string svg = base.string() + ".svg";
    EXPECT_EQ(Python("import xml.etree.ElementTree as E; r = E.parse(\"" + svg +
                     "\").getroot(); assert r.tag.endswith(\"svg\"); assert r.get(\"width\") == \"252pt\", r.get(\"width\")"),
              0)
        << svg;
    // PNG: the same width at 300 dpi.
    EXPECT_EQ(ReadPng(base.string() + ".png").width, 1050) << name;
  }
  o.size = "two-column";
  o.formats = {"svg"};
  PlotRun(dir_.string(), o);
  EXPECT_EQ(Python("import xml.etree.ElementTree as E; assert E.parse(\"" + (dir_ / "plots" / "speeds.svg").string() +
                   "\").getroot().get(\"width\") == \"515.52pt\""),
            0);  // 7.16 in
  EXPECT_FALSE(fs::exists(dir_ / "plots" / "wheel_slip.png"));
  o.formats = {"tiff"};
  EXPECT_THROW(PlotRun(dir_.string(), o), RenderError);
}

// A Bullet-like log (wheel slip columns) whose robot crosses a friction
// patch from t = 1 to 2 s: a wheel-slip figure, shaded in the patch's colour
// only when the patch is given; a blank (not yet measured) cell is no error.
TEST_F(Plots, AWheelSlipFigureForBulletLogsShadesTheTimeOnAPatch) {
  if (!HasMatplotlib()) GTEST_SKIP() << "python3-matplotlib not installed";
  std::ofstream log(dir_ / "log.csv");
  log << "t,r1.x,r1.y,r1.theta,r1.v,r1.w,r1.wheel0.slip_ratio,r1.wheel0.lateral_slip,r1.wheel1.slip_ratio,"
         "r1.wheel1.lateral_slip\n";
  for (int k = 0; k <= 300; ++k) {
    const double t = 0.01 * k;
    log << t << "," << t << ",0,0,1,0," << (k == 0 ? "" : std::to_string(0.1 * std::sin(t))) << ",0.01,"
        << 0.05 * t << ",-0.01\n";
  }
  log.close();
  PlotOptions o;
  o.patches = {{"wet", 1.0, -1.0, 2.0, 1.0, 0.1}};
  o.ground_friction = 1.0;
  const std::vector<std::string> written = PlotRun(dir_.string(), o);
  const fs::path slip = dir_ / "plots" / "wheel_slip.png";
  ASSERT_TRUE(fs::exists(slip));
  // The patch's shade (the renderer's ice tint, 90 % towards it for friction 0.1).
  const Rgb shade{static_cast<std::uint8_t>(std::lround(255 * (0.94 + (0.50 - 0.94) * 0.9))),
                  static_cast<std::uint8_t>(std::lround(255 * (0.94 + (0.70 - 0.94) * 0.9))),
                  static_cast<std::uint8_t>(std::lround(255 * (0.92 + (0.92 - 0.92) * 0.9)))};
  auto shaded = [&shade](const Image& im) {
    int n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const Rgb p = im.At(x, y);
        n += std::abs(p.r - shade.r) <= 3 && std::abs(p.g - shade.g) <= 3 && std::abs(p.b - shade.b) <= 3;
      }
    return n;
  };
  const Image with = ReadPng(slip.string());
  o.patches.clear();
  PlotRun(dir_.string(), o);
  const Image without = ReadPng(slip.string());
  EXPECT_GT(shaded(with), 20000);  // a third of each panel's width, both panels
  EXPECT_LT(shaded(without), 50);
}

// Axis units come from log.schema.json when it lies beside the log.
TEST_F(Plots, UnitsComeFromTheLogsTableSchema) {
  if (!HasMatplotlib()) GTEST_SKIP() << "python3-matplotlib not installed";
  PlotOptions o;
  o.formats = {"svg"};
  const std::string script = DefaultPlotScript();
  auto labels = [&] {
    const std::string command = "/usr/bin/python3 '" + script + "' '" + dir_.string() + "' --format svg --svg-text >/dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return Slurp(dir_ / "plots" / "formation_errors.svg");
  };
  const std::string before = labels();
  EXPECT_NE(before.find("l error (m)"), std::string::npos);
  std::ofstream(dir_ / "log.schema.json")
      << R"({"fields": [{"name": "r2.l_err_true", "type": "number", "unit": "mm"},
                       {"name": "r2.psi_err_true", "type": "number", "unit": "deg"}], "missingValues": [""]})";
  const std::string after = labels();
  EXPECT_NE(after.find("l error (mm)"), std::string::npos);
  EXPECT_NE(after.find("psi error (deg)"), std::string::npos);
  EXPECT_EQ(after.find("l error (m)"), std::string::npos);
}

}  // namespace
}  // namespace formation::render

namespace formation::render {
namespace {

// The region-of-attraction figure: a panel per law and step, each start
// coloured by its verdict; a map with one diverging start of four at the
// coarser step shows that cell's red over a panel's quarter, and the
// still-avoiding blue only in the legend.
TEST(RegionPlots, ColourEachStartByItsVerdict) {
  const fs::path dir = fs::temp_directory_path() / "formation_render_region_plots";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "regions.json") << R"([{"sweep": "sim2", "law": "mapped", "steps": ["1e-4", "1e-5"],
    "dl": ["0", "200"], "dpsi": ["0", "0.5"],
    "verdict": [[["converges", "diverges"], ["not_settled", "converges"]],
                [["converges", "converges"], ["converges", "converges"]]]}])";
  std::vector<std::string> written;
  try {
    written = PlotRegions((dir / "regions.json").string(), (dir / "images").string());
  } catch (const RenderError& e) {
    if (std::string(e.what()).find("matplotlib") != std::string::npos) GTEST_SKIP() << e.what();
    throw;
  }
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0], fs::absolute(dir / "images" / "regions_sim2.png").string());
  const Image im = ReadPng(written[0]);
  auto count = [&](int r, int g, int b) {
    long n = 0;
    for (std::size_t i = 0; i + 2 < im.rgb.size(); i += 3)
      n += std::abs(im.rgb[i] - r) < 8 && std::abs(im.rgb[i + 1] - g) < 8 && std::abs(im.rgb[i + 2] - b) < 8;
    return n;
  };
  const long green = count(0x2e, 0x7d, 0x32), red = count(0xc6, 0x28, 0x28), yellow = count(0xf9, 0xa8, 0x25),
             blue = count(0x6a, 0x8f, 0xd0);
  EXPECT_GT(red, 2000) << "the diverging start";
  EXPECT_GT(yellow, 2000) << "the start that does not settle";
  EXPECT_GT(green, 5 * red) << "six converging starts of eight";
  EXPECT_LT(blue, red / 5) << "no start still avoids: blue in the legend only";
  std::ofstream(dir / "bad.json") << "{";
  EXPECT_THROW(PlotRegions((dir / "bad.json").string(), (dir / "images").string()), RenderError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formation::render
