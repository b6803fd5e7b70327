// Reading log.csv: numeric columns by name, the status and mode columns as
// text, and malformed files rejected with the file and line.
#include "formation/render/run_log.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include <cmath>

#include "formation/render/render_error.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

constexpr const char* kLog =
    "t,r1.x,r1.y,r1.theta,r1.v,r1.w,r2.l,r2.psi,r2.u0,r2.u1,r2.mode,r2.status\n"
    "0,0,0,0,0.1,0,0.5,2.1,0,0,leader_follower,hold_no_sample\n"
    "0.02,0.002,0,0,0.1,0,0.5,2.1,0.1,-0.2,leader_obstacle,ok\r\n"
    "0.04,0.004,1e-3,-3.14,0.1,0,nan,inf,0.1,-0.2,leader_obstacle,ok\n";

TEST(RunLog, ReadsNumbersByNameAndStatusesAsText) {
  const RunLog log = ParseRunLog(kLog, "log.csv");
  EXPECT_EQ(log.rows, 3u);
  ASSERT_EQ(log.columns.size(), 12u);
  EXPECT_EQ(log.t(), (std::vector<double>{0.0, 0.02, 0.04}));
  EXPECT_DOUBLE_EQ(log.Numbers("r1.y")[2], 1e-3);
  EXPECT_DOUBLE_EQ(log.Numbers("r1.theta")[2], -3.14);
  EXPECT_TRUE(std::isnan(log.Numbers("r2.l")[2]));
  EXPECT_TRUE(std::isinf(log.Numbers("r2.psi")[2]));
  const RunLog::Column& status = log.columns[log.Find("r2.status")];
  EXPECT_TRUE(status.is_text);
  EXPECT_EQ(status.text, (std::vector<std::string>{"hold_no_sample", "ok", "ok"}));
  EXPECT_EQ(log.columns[log.Find("r2.mode")].text[1], "leader_obstacle");
  EXPECT_EQ(log.Find("r9.x"), -1);
}

// An empty cell is a value not there yet (a measured column before the
// sensor's first sample): NaN, as log.schema.json's missingValues say.
TEST(RunLog, EmptyCellsReadAsNaN) {
  const RunLog log = ParseRunLog("t,r2.l,r2.l_rate,r2.status\n0,,,hold_no_sample\n0.02,0.5,,ok\n0.04,0.51,0.5,ok\n",
                                 "log.csv");
  ASSERT_EQ(log.rows, 3u);
  EXPECT_TRUE(std::isnan(log.Numbers("r2.l")[0]));
  EXPECT_DOUBLE_EQ(log.Numbers("r2.l")[1], 0.5);
  EXPECT_TRUE(std::isnan(log.Numbers("r2.l_rate")[1]));
  EXPECT_DOUBLE_EQ(log.Numbers("r2.l_rate")[2], 0.5);
}

TEST(RunLog, AskingForAMissingOrTextColumnNamesIt) {
  const RunLog log = ParseRunLog(kLog, "DIR/log.csv");
  try {
    log.Numbers("r3.x");
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_STREQ(e.what(), "DIR/log.csv: no column r3.x");
  }
  EXPECT_THROW(log.Numbers("r2.status"), RenderError);
}

void ExpectError(const std::string& text, const std::string& expected) {
  try {
    ParseRunLog(text, "log.csv");
    FAIL() << "no error for: " << text;
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

TEST(RunLog, RejectsMalformedFilesWithTheLine) {
  ExpectError("", "empty log");
  ExpectError("x,t\n1,2\n", "log.csv:1: expected a header starting with the time column t");
  ExpectError("t,a.x\n0,1\n0.1\n", "log.csv:3: expected 2 values, found 1");
  ExpectError("t,a.x\n0,1\n0.1,one\n", "log.csv:3: a.x: expected a number, found 'one'");
  ExpectError("t,a.x\n0.2,1\n0.1,1\n", "log.csv:3: t goes backwards");
  EXPECT_THROW(ReadRunLog("/nonexistent/log.csv"), RenderError);
}

// Times no run writes: the work of drawing or exporting a log is bounded by
// its size only when its times are finite and within a run's length.
TEST(RunLog, RejectsTimesNoRunWrites) {
  ExpectError("t,a.x\n0,1\n1e308,1\n", "log.csv:3: t: expected a time from 0 to 1e6 s, found '1e308'");
  ExpectError("t,a.x\nnan,1\n0.1,1\n", "log.csv:2: t: expected a time from 0 to 1e6 s, found 'nan'");
  ExpectError("t,a.x\n0,1\ninf,1\n", "log.csv:3: t: expected a time from 0 to 1e6 s, found 'inf'");
  ExpectError("t,a.x\n-0.5,1\n0,1\n", "log.csv:2: t: expected a time from 0 to 1e6 s, found '-0.5'");
  ExpectError("t,a.x\n0,1\n1000000.5,1\n", "log.csv:3: t: expected a time from 0 to 1e6 s");
  ExpectError("t,a.x\n0,1\n0." + std::string(100, '0') + "1e309,1\n", "found '0.000000000000000000000000000000...'");
  EXPECT_EQ(ParseRunLog("t,a.x\n0,1\n1e6,nan\n", "log.csv").rows, 2u);  // other columns may hold any number
}

TEST(RunLog, ReadsOnlyRegularFilesWithinBounds) {
  const fs::path dir = fs::temp_directory_path() / ("formation_run_log_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path fifo = dir / "log.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {fifo.string(), std::string("/dev/zero"), std::string("/dev/urandom"), dir.string()}) {
    try {
      ReadRunLog(path);
      ADD_FAILURE() << path;
    } catch (const RenderError& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": cannot open the log (it is "), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
  // More columns than the limit: refused before any column is allocated.
  std::string header = "t";
  for (std::size_t i = 0; i < kMaxLogColumns; ++i) header += ",c";
  ExpectError(header + "\n", "log.csv:1: 100001 columns, more than the limit of 100000");
}

}  // namespace
}  // namespace formation::render
