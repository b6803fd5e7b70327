// A run as an MCAP file for Foxglove, checked with an independent reader
// (@mcap/core under node): the foxglove schemas exactly as Foxglove publishes
// them, every message valid against its schema, message counts from the log,
// values equal to log.csv's, the scene (robots in their role colours locked
// to their frames, sensors, patches, trails, desired positions), a layout
// whose panels name topics and frames the file has; `formation export`
// from a finished run gives the same file as `formation run --mcap`.
#include "formation/render/mcap_export.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "formation/render/render_error.h"
#include "formation/render/run_log.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"
#include "mcap_reader.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;
using testing::ReadMcapWithReference;

int RunCli(const std::string& args, std::string* output = nullptr) {
  const std::string command = std::string(FORMATION_CLI) + " " + args + " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) text.append(buffer, n);
  const int status = pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path TestDir() {
  return fs::temp_directory_path() /
         ("formation_mcap_export_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
}

// The shipped Bullet world for 3 s: three TurtleBot3s from their URDF, a
// low-friction patch, sensors with a range, wheel slip in the log. Made once
// per process (CTest runs each test in its own); a failure to make it fails
// every test that needs it.
struct BulletRun {
  fs::path dir;
  std::optional<RunLog> log;
  nlohmann::json found;
  std::string error;  // empty: made
  ~BulletRun() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const BulletRun& MadeBulletRun() {
  static BulletRun run = [] {
    BulletRun r;
    r.dir = fs::temp_directory_path() / ("formation_mcap_export_test_bullet_" + std::to_string(getpid()));
    fs::remove_all(r.dir);
    const std::string world = std::string(FORMATION_SOURCE_DIR) + "/worlds/default.yaml";
    std::string output;
    if (RunCli("run " + world + " --duration 3 --quiet --mcap --out " + r.dir.string(), &output) != 0) {
      r.error = "formation run failed: " + output;
      return r;
    }
    r.log = ReadRunLog((r.dir / "log.csv").string());
    const auto read = ReadMcapWithReference(
        (r.dir / "run.mcap").string(),
        {"--sample", "/r2/link:l_err_true", "--sample", "/r3/link:l23_err", "--sample", "/r3/link:status",
         "--sample", "/r1/wheels:wheel0.slip_ratio", "--sample", "/r2/wheels:wheel1.lateral_slip", "--sample",
         "/r1/pose:pose.position.x", "--sample", "/r3/state:theta", "--sample", "/tf:child_frame_id", "--sample",
         "/tf:translation.y", "--first", "/scene/static", "--first", "/scene/dynamic"});
    if (read.exit_code != 0) {
      r.error = "the reader failed: " + read.output;
      return r;
    }
    r.found = read.found;
    return r;
  }();
  return run;
}

class BulletRunMcap : public ::testing::Test {
 protected:
  void SetUp() override {
    const BulletRun& run = MadeBulletRun();
    ASSERT_TRUE(run.error.empty()) << run.error;
    dir_ = &run.dir;
    log_ = &*run.log;
    found_ = &run.found;
  }
  std::vector<double> Sample(const std::string& spec) const {
    std::vector<double> v;
    for (const nlohmann::json& x : (*found_)["samples"][spec]) v.push_back(x.is_null() ? NAN : x.get<double>());
    return v;
  }
  const fs::path* dir_ = nullptr;
  const RunLog* log_ = nullptr;
  const nlohmann::json* found_ = nullptr;
};

TEST_F(BulletRunMcap, TheSummaryIndexesSchemasChannelsAndCompressedChunks) {
  ASSERT_TRUE(found_);
  const nlohmann::json& f = *found_;
  std::map<std::string, nlohmann::json> schemas;
  for (const nlohmann::json& s : f["schemas"]) schemas[s["name"]] = s;
  for (const char* name : {"foxglove.FrameTransform", "foxglove.PoseInFrame", "foxglove.SceneUpdate"}) {
    ASSERT_TRUE(schemas.count(name)) << name;
    EXPECT_EQ(schemas[name]["encoding"], "jsonschema");
    EXPECT_TRUE(schemas[name]["matchesFoxglove"].get<bool>()) << name << " differs from @foxglove/schemas";
  }
  for (const nlohmann::json& c : f["channels"]) EXPECT_EQ(c["messageEncoding"], "json") << c["topic"];
  EXPECT_EQ(f["statistics"]["schemaCount"], f["schemas"].size());
  EXPECT_EQ(f["statistics"]["channelCount"], f["channels"].size());
  EXPECT_GE(f["statistics"]["chunkCount"].get<int>(), 1);
  for (const nlohmann::json& c : f["chunkIndexes"]) EXPECT_EQ(c["compression"], "zstd");
  EXPECT_EQ(f["dataSectionCrc"]["stored"], f["dataSectionCrc"]["computed"]);
  EXPECT_EQ(f["summaryOffsets"], (nlohmann::json{3, 4, 8, 11, 13}));
  EXPECT_TRUE(f["invalid"].empty()) << f["invalid"].dump();
  EXPECT_EQ(f["outOfOrder"], 0);
  EXPECT_EQ(f["metadata"][0]["name"], "formation");
  EXPECT_EQ(f["statistics"]["messageEndTime"], 3000000000);
}

TEST_F(BulletRunMcap, MessageCountsFollowTheLog) {
  ASSERT_TRUE(found_);
  const nlohmann::json& counts = (*found_)["counts"];
  const int rows = static_cast<int>(log_->rows);
  ASSERT_EQ(rows, 151);  // 3 s at 50 Hz, and t = 0
  EXPECT_EQ(counts["/tf"], 3 * rows);
  for (const char* topic : {"/r1/pose", "/r2/pose", "/r3/pose", "/r1/state", "/r2/state", "/r3/state", "/r2/link",
                            "/r3/link", "/r1/wheels", "/r2/wheels", "/r3/wheels"})
    EXPECT_EQ(counts[topic], rows) << topic;
  EXPECT_EQ(counts["/scene/static"], 1);
  EXPECT_EQ(counts["/scene/dynamic"], 31);  // 10 Hz over 3 s, and t = 0
  int total = 0;
  for (const auto& [topic, n] : counts.items()) total += n.get<int>();
  EXPECT_EQ((*found_)["statistics"]["messageCount"], total);
  EXPECT_EQ((*found_)["streamCounts"], counts);
}

TEST_F(BulletRunMcap, ValuesAreTheLogsToTheLastBit) {
  ASSERT_TRUE(found_);
  auto expect_column = [&](const std::string& spec, const std::string& column) {
    const std::vector<double> got = Sample(spec);
    const std::vector<double>& want = log_->Numbers(column);
    ASSERT_EQ(got.size(), want.size()) << spec;
    for (std::size_t i = 0; i < want.size(); ++i) {
      if (std::isnan(want[i])) {
        EXPECT_TRUE(std::isnan(got[i])) << spec << " row " << i;
      } else {
        ASSERT_EQ(got[i], want[i]) << spec << " row " << i;
      }
    }
  };
  expect_column("/r2/link:l_err_true", "r2.l_err_true");
  expect_column("/r3/link:l23_err", "r3.l23_err");
  expect_column("/r1/wheels:wheel0.slip_ratio", "r1.wheel0.slip_ratio");
  expect_column("/r2/wheels:wheel1.lateral_slip", "r2.wheel1.lateral_slip");
  expect_column("/r1/pose:pose.position.x", "r1.x");
  expect_column("/r3/state:theta", "r3.theta");
  const auto& status = (*found_)["samples"]["/r3/link:status"];
  const RunLog::Column& want = log_->columns[log_->Find("r3.status")];
  ASSERT_EQ(status.size(), want.text.size());
  for (std::size_t i = 0; i < want.text.size(); ++i) EXPECT_EQ(status[i], want.text[i]);
  // /tf: r1, r2, r3 in turn at every row, world -> R/base_footprint.
  const auto& frames = (*found_)["samples"]["/tf:child_frame_id"];
  const std::vector<double> y = Sample("/tf:translation.y");
  ASSERT_EQ(frames.size(), 3 * log_->rows);
  for (std::size_t row = 0; row < log_->rows; ++row)
    for (int r = 0; r < 3; ++r) {
      const std::string name = "r" + std::to_string(r + 1);
      ASSERT_EQ(frames[3 * row + r], name + "/base_footprint");
      ASSERT_EQ(y[3 * row + r], log_->Numbers(name + ".y")[row]);
    }
}

TEST_F(BulletRunMcap, TheSceneHasTheRobotsInRoleColoursSensorsPatchesAndTrails) {
  ASSERT_TRUE(found_);
  const nlohmann::json& scene = (*found_)["first"]["/scene/static"];
  std::map<std::string, nlohmann::json> entities;
  for (const nlohmann::json& e : scene["entities"]) entities[e["id"]] = e;
  const Colour palette[3] = {PaletteColour(0), PaletteColour(1), PaletteColour(2)};
  for (int r = 0; r < 3; ++r) {
    const std::string name = "r" + std::to_string(r + 1);
    ASSERT_TRUE(entities.count("robot/" + name)) << name;
    const nlohmann::json& e = entities["robot/" + name];
    EXPECT_EQ(e["frame_id"], name + "/base_footprint");
    EXPECT_TRUE(e["frame_locked"].get<bool>());
    // The burger's meshes: its base plates in the robot's role colour.
    ASSERT_GE(e["triangles"].size(), 3u) << name;
    const nlohmann::json& base = e["triangles"][0];
    EXPECT_GT(base["indices"].size(), 300u);
    EXPECT_NEAR(base["color"]["r"].get<double>(), palette[r].r, 1e-5);
    EXPECT_NEAR(base["color"]["g"].get<double>(), palette[r].g, 1e-5);
    EXPECT_NEAR(base["color"]["b"].get<double>(), palette[r].b, 1e-5);
  }
  for (const char* sensor : {"sensor/r2", "sensor/r3"}) {
    ASSERT_TRUE(entities.count(sensor)) << sensor;
    EXPECT_FALSE(entities[sensor]["triangles"][0]["points"].empty());
  }
  EXPECT_FALSE(entities.count("sensor/r1"));  // the leader has no sensor
  ASSERT_TRUE(entities.count("patches"));
  ASSERT_EQ(entities["patches"]["cubes"].size(), 1u);  // wet: x 1.5 .. 2.5, y -2 .. 2
  EXPECT_NEAR(entities["patches"]["cubes"][0]["pose"]["position"]["x"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(entities["patches"]["cubes"][0]["size"]["y"].get<double>(), 4.0, 1e-9);

  const nlohmann::json& dynamic = (*found_)["first"]["/scene/dynamic"];
  std::set<std::string> ids;
  for (const nlohmann::json& e : dynamic["entities"]) ids.insert(e["id"]);
  for (const char* id : {"desired/r2", "desired/r3"}) EXPECT_TRUE(ids.count(id)) << id;
}

TEST_F(BulletRunMcap, TheLayoutShowsTheTopDownViewAndTheErrorPlotsOfThisFile) {
  ASSERT_TRUE(found_);
  const nlohmann::json layout = nlohmann::json::parse(Slurp(*dir_ / "foxglove_layout.json"));
  std::set<std::string> topics;
  for (const nlohmann::json& c : (*found_)["channels"]) topics.insert(c["topic"]);
  const nlohmann::json& view = layout["configById"]["3D!formation"];
  EXPECT_EQ(view["followTf"], "r1/base_footprint");  // the leader
  EXPECT_FALSE(view["cameraState"]["perspective"].get<bool>());
  EXPECT_EQ(view["cameraState"]["phi"], 0.0);  // straight down
  for (const auto& [topic, settings] : view["topics"].items()) EXPECT_TRUE(topics.count(topic)) << topic;
  int plots = 0;
  for (const auto& [id, panel] : layout["configById"].items()) {
    if (id.rfind("Plot!", 0) != 0) continue;
    ++plots;
    for (const nlohmann::json& path : panel["paths"]) {
      const std::string value = path["value"];
      const std::string topic = value.substr(0, value.find('.'));
      EXPECT_TRUE(topics.count(topic)) << value;
      const std::string field = value.substr(value.find('.') + 1);
      EXPECT_GE(log_->Find(topic.substr(1, topic.find('/', 1) - 1) + "." + field), 0) << value;
    }
  }
  EXPECT_EQ(plots, 4);  // r2: l, psi; r3: l13, l23
  EXPECT_EQ(layout["layout"]["first"], "3D!formation");
}

TEST_F(BulletRunMcap, ExportFromTheFinishedRunGivesTheSameFile) {
  ASSERT_TRUE(found_);
  const fs::path again = *dir_ / "again";
  std::string output;
  ASSERT_EQ(RunCli("export " + dir_->string() + " --mcap --quiet --out " + again.string(), &output), 0) << output;
  EXPECT_EQ(Slurp(again / "run.mcap"), Slurp(*dir_ / "run.mcap"));
  EXPECT_EQ(Slurp(again / "foxglove_layout.json"), Slurp(*dir_ / "foxglove_layout.json"));
  EXPECT_EQ(RunCli("export " + dir_->string(), &output), 2);
  EXPECT_NE(output.find("--mcap"), std::string::npos) << output;
  EXPECT_EQ(RunCli("export " + (*dir_ / "nowhere").string() + " --mcap", &output), 1);
  EXPECT_NE(output.find("log.csv"), std::string::npos) << output;
}

// What the file records names the run's files, not where its folder is: two
// identical runs, in two folders, give the same bytes, and so does an export
// of either into a third.
TEST(McapExport, TheSameRunGivesTheSameBytesWhereverItsFolderIs) {
  const fs::path dir = TestDir();
  fs::remove_all(dir);
  const std::string run = "run " + std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml --quiet --duration 2 --mcap --out ";
  std::string output;
  ASSERT_EQ(RunCli(run + (dir / "a").string(), &output), 0) << output;
  ASSERT_EQ(RunCli(run + (dir / "elsewhere" / "b").string(), &output), 0) << output;
  ASSERT_EQ(Slurp(dir / "a" / "log.csv"), Slurp(dir / "elsewhere" / "b" / "log.csv"));
  const std::string bytes = Slurp(dir / "a" / "run.mcap");
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_TRUE(bytes == Slurp(dir / "elsewhere" / "b" / "run.mcap"));
  ASSERT_EQ(RunCli("export " + (dir / "a").string() + " --mcap --quiet --out " + (dir / "c").string(), &output), 0)
      << output;
  EXPECT_TRUE(bytes == Slurp(dir / "c" / "run.mcap"));
  fs::remove_all(dir);
}

// The dynamic scene comes at most once a row, whatever the times and the
// rate: a log of two rows a million seconds apart at 100,000 scenes a second
// is as quick as at 10 (a loop stepping through the gap took 10^11 turns).
TEST(McapExport, TheWorkIsBoundedByTheLogsRowsNotItsTimes) {
  const fs::path dir = TestDir();
  fs::remove_all(dir);
  const RunLog log = ParseRunLog("t,r1.x,r1.y,r1.theta\n0,0,0,0\n1000000,1,0,0\n", "log.csv");
  McapExportOptions slow, fast;
  slow.scene_rate = 10;
  fast.scene_rate = 1e5;
  const auto start = std::chrono::steady_clock::now();
  const McapExportResult few = ExportMcap(log, nullptr, (dir / "few.mcap").string(), ReplayOptions{}, slow);
  const McapExportResult many = ExportMcap(log, nullptr, (dir / "many.mcap").string(), ReplayOptions{}, fast);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
  EXPECT_EQ(few.messages, many.messages);
  fs::remove_all(dir);
}

// A log whose first rows have blank (not yet measured) cells, with a table
// schema beside it: the blanks are left out of their messages and the
// topic's JSON Schema carries the units and meanings.
TEST(McapExport, BlankCellsAreLeftOutAndTheTableSchemaDescribesTheFields) {
  const fs::path dir = TestDir();
  fs::remove_all(dir);
  constexpr const char* kWorld = R"(
engine: kinematic
time_step: 0.01
duration: 1
log_rate: 20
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
  const WorldSpec world = ParseWorld(kWorld, "blank.yaml");
  RunOptions run;
  run.out_dir = dir.string();
  run.progress = false;
  RunWorld(world, run);
  // Blank the measured columns of the first three rows, and describe two columns.
  std::string text = Slurp(dir / "log.csv");
  RunLog parsed = ParseRunLog(text, "log.csv");
  const int l_column = parsed.Find("r2.l"), err_column = parsed.Find("r2.l_err");
  std::stringstream in(text), out;
  std::string line;
  for (int n = 0; std::getline(in, line); ++n) {
    if (n >= 2 && n <= 4) {  // data rows 1 to 3
      std::vector<std::string> cells;
      std::stringstream cs(line);
      for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
      cells[l_column] = cells[err_column] = "";
      line.clear();
      for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + cells[i];
    }
    out << line << "\n";
  }
  std::ofstream(dir / "log.csv") << out.str();
  std::ofstream(dir / "log.schema.json")
      << R"({"fields": [{"name": "t", "type": "number", "unit": "s", "description": "simulated time"},
                       {"name": "r2.l", "type": "number", "unit": "m", "description": "measured distance to the leader"},
                       {"name": "r2.status", "type": "string", "description": "controller status"}],
             "missingValues": [""]})";
  const RunLog log = ReadRunLog((dir / "log.csv").string());
  ASSERT_TRUE(log.has_schema);
  EXPECT_TRUE(std::isnan(log.Numbers("r2.l")[1]));
  ExportMcap(log, &world, (dir / "run.mcap").string(), ReplayOptions{});
  const auto read = ReadMcapWithReference((dir / "run.mcap").string(), {"--sample", "/r2/link:l", "--sample",
                                                                        "/r2/link:l_err", "--sample", "/r2/link:psi"});
  ASSERT_EQ(read.exit_code, 0) << read.output;
  const nlohmann::json& f = read.found;
  EXPECT_TRUE(f["invalid"].empty()) << f["invalid"].dump();
  const auto& l = f["samples"]["/r2/link:l"];
  const auto& psi = f["samples"]["/r2/link:psi"];
  ASSERT_EQ(l.size(), log.rows);
  for (int row = 1; row <= 3; ++row) {
    EXPECT_TRUE(l[row].is_null()) << row;
    EXPECT_TRUE(f["samples"]["/r2/link:l_err"][row].is_null()) << row;
    EXPECT_FALSE(psi[row].is_null()) << row;
  }
  EXPECT_EQ(l[4].get<double>(), log.Numbers("r2.l")[4]);
  nlohmann::json link;
  for (const nlohmann::json& s : f["schemas"])
    if (s["name"] == "formation/r2/link") link = s;
  ASSERT_FALSE(link.is_null());
  EXPECT_EQ(link["properties"]["l"]["description"], "measured distance to the leader (log.csv r2.l) [m]");
  EXPECT_EQ(link["properties"]["status"]["type"], "string");
  EXPECT_EQ(link["properties"]["u0"]["description"], "log.csv column r2.u0");  // not described: the column's name
  fs::remove_all(dir);
}

// The shipped layout (render/foxglove/formation_layout.json) is the one the
// export writes for the default world, so it cannot drift from the topics.
TEST(McapExport, TheShippedLayoutIsTheDefaultWorldsLayout) {
  const fs::path dir = TestDir();
  fs::remove_all(dir);
  WorldSpec world = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml");
  world.duration = 0.5;
  RunOptions run;
  run.out_dir = dir.string();
  run.progress = false;
  RunWorld(world, run);
  const RunLog log = ReadRunLog((dir / "log.csv").string());
  EXPECT_EQ(FoxgloveLayout(log, &world, ReplayOptions{}),
            Slurp(fs::path(FORMATION_SOURCE_DIR) / "render" / "foxglove" / "formation_layout.json"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formation::render
