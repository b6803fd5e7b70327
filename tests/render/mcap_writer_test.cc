// The MCAP writer, read back by an independent reader (@mcap/core under
// node): the summary (statistics, schemas, channels, chunk indexes, summary
// offsets), every message in order with its bytes, real CRCs (a flipped byte
// is caught), and a file that is either whole or not there.
#include "formation/render/mcap_writer.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "formation/render/render_error.h"
#include "mcap_reader.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;
using testing::ReadMcapWithReference;

class McapWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_mcap_writer_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Three channels on two schemas, `n` messages each, interleaved in time.
  std::string Write(const McapOptions& options, int n = 2000) {
    const std::string path = (dir_ / "test.mcap").string();
    McapWriter w(path, options);
    const auto point = w.AddSchema("test.Point", "jsonschema",
                                   R"({"type":"object","properties":{"k":{"type":"integer"},"x":{"type":"number"}}})");
    const auto text = w.AddSchema("test.Text", "jsonschema", R"({"type":"object","properties":{"s":{"type":"string"}}})");
    const auto a = w.AddChannel(point, "/a", "json", {{"unit", "m"}});
    const auto b = w.AddChannel(point, "/b", "json");
    const auto c = w.AddChannel(text, "/c", "json");
    w.AddMetadata("run", {{"world", "w.yaml"}, {"seed", "7"}});
    for (int k = 0; k < n; ++k) {
      const std::uint64_t t = 1000000ull * static_cast<std::uint64_t>(k);
      w.Write(a, t, "{\"k\":" + std::to_string(k) + ",\"x\":" + std::to_string(0.5 * k) + "}");
      w.Write(b, t + 10, "{\"k\":" + std::to_string(-k) + ",\"x\":" + std::to_string(k * k) + "}");
      w.Write(c, t + 20, "{\"s\":\"" + std::string(static_cast<std::size_t>(k % 50), 'z') + "\"}");
    }
    EXPECT_EQ(w.message_count(), 3u * n);
    w.Close();
    written_chunks_ = w.chunk_count();
    return path;
  }
  fs::path dir_;
  std::uint32_t written_chunks_ = 0;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST_F(McapWriterTest, TheReferenceReaderIndexesEveryMessage) {
  McapOptions options;
  options.chunk_size = 16 * 1024;  // many chunks
  const std::string path = Write(options);
  const std::string bytes = Slurp(path);
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GE(bytes.size(), 16u);
  EXPECT_EQ(bytes.substr(0, 8), magic);
  EXPECT_EQ(bytes.substr(bytes.size() - 8), magic);
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  const auto run = ReadMcapWithReference(path, {"--sample", "/a:k", "--sample", "/b:x", "--sample", "/c:s"});
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json& f = run.found;
  EXPECT_EQ(f["header"]["library"], "formation");
  const nlohmann::json& s = f["statistics"];
  EXPECT_EQ(s["messageCount"], 6000);
  EXPECT_EQ(s["schemaCount"], 2);
  EXPECT_EQ(s["channelCount"], 3);
  EXPECT_EQ(s["metadataCount"], 1);
  EXPECT_EQ(s["chunkCount"], written_chunks_);
  EXPECT_GT(written_chunks_, 3u);
  EXPECT_EQ(s["messageStartTime"], 0);
  EXPECT_EQ(s["messageEndTime"], 1999000020);
  for (const char* id : {"1", "2", "3"}) EXPECT_EQ(s["channelMessageCounts"][id], 2000) << id;
  // Summary groups: schemas, channels, chunk indexes, statistics, metadata indexes.
  EXPECT_EQ(f["summaryOffsets"], (nlohmann::json{3, 4, 8, 11, 13}));
  EXPECT_EQ(f["dataSectionCrc"]["stored"], f["dataSectionCrc"]["computed"]);
  EXPECT_NE(f["dataSectionCrc"]["stored"], 0);
  ASSERT_EQ(f["chunkIndexes"].size(), written_chunks_);
  std::int64_t previous_end = -1;
  for (const nlohmann::json& c : f["chunkIndexes"]) {
    EXPECT_EQ(c["compression"], "zstd");
    EXPECT_LT(c["compressedSize"].get<std::int64_t>(), c["uncompressedSize"].get<std::int64_t>());
    EXPECT_GE(c["messageStartTime"].get<std::int64_t>(), previous_end);  // chunks in time order
    previous_end = c["messageEndTime"];
  }
  EXPECT_EQ(f["metadata"], (nlohmann::json::array({{{"name", "run"}, {"metadata", {{"seed", "7"}, {"world", "w.yaml"}}}}})));
  EXPECT_EQ(f["channels"][0]["topic"], "/a");
  EXPECT_EQ(f["channels"][0]["metadata"]["unit"], "m");
  EXPECT_EQ(f["channels"][2]["schemaId"], 2);
  EXPECT_EQ(f["schemas"][1]["name"], "test.Text");
  for (const char* topic : {"/a", "/b", "/c"}) {
    EXPECT_EQ(f["counts"][topic], 2000) << topic;
    EXPECT_EQ(f["streamCounts"][topic], 2000) << topic;
  }
  EXPECT_TRUE(f["streamDone"].get<bool>());
  EXPECT_EQ(f["outOfOrder"], 0);
  EXPECT_TRUE(f["invalid"].empty()) << f["invalid"];
  // Every message's bytes as written, in order.
  const auto& ks = f["samples"]["/a:k"];
  const auto& xs = f["samples"]["/b:x"];
  const auto& ss = f["samples"]["/c:s"];
  ASSERT_EQ(ks.size(), 2000u);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(ks[k], k);
    ASSERT_EQ(xs[k].get<double>(), static_cast<double>(k * k));
    ASSERT_EQ(ss[k].get<std::string>().size(), static_cast<std::size_t>(k % 50));
  }
}

TEST_F(McapWriterTest, UncompressedChunksReadTheSame) {
  McapOptions options;
  options.compress = false;
  options.chunk_size = 64 * 1024;
  const std::string path = Write(options, 500);
  const auto run = ReadMcapWithReference(path, {"--sample", "/a:k"});
  ASSERT_EQ(run.exit_code, 0) << run.output;
  for (const nlohmann::json& c : run.found["chunkIndexes"]) {
    EXPECT_EQ(c["compression"], "");
    EXPECT_EQ(c["compressedSize"], c["uncompressedSize"]);
  }
  EXPECT_EQ(run.found["statistics"]["messageCount"], 1500);
  EXPECT_EQ(run.found["samples"]["/a:k"].back(), 499);
}

// The CRCs are real: one flipped byte inside a chunk is caught by the reader.
TEST_F(McapWriterTest, AFlippedByteFailsTheChunkCrc) {
  McapOptions options;
  options.compress = false;
  const std::string path = Write(options, 200);
  std::string bytes = Slurp(path);
  const std::size_t at = bytes.find("zzzzzzzzzz");  // inside a message of /c, in the chunk
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'y';
  const std::string bad = (dir_ / "bad.mcap").string();
  std::ofstream(bad, std::ios::binary) << bytes;
  const auto run = ReadMcapWithReference(bad);
  EXPECT_NE(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("CRC"), std::string::npos) << run.output;
}

TEST_F(McapWriterTest, AFileNotClosedLeavesTheEarlierOneWhole) {
  const std::string path = (dir_ / "run.mcap").string();
  std::ofstream(path) << "earlier";
  {
    McapWriter w(path);
    const auto s = w.AddSchema("s", "jsonschema", "{}");
    w.Write(w.AddChannel(s, "/x", "json"), 0, "{}");
  }  // destroyed without Close(): interrupted
  EXPECT_EQ(Slurp(path), "earlier");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  try {
    McapWriter w((dir_ / "missing" / "run.mcap").string());
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/run.mcap.tmp"), std::string::npos) << e.what();
  }
  McapWriter w((dir_ / "other.mcap").string());
  EXPECT_THROW(w.Write(9, 0, "{}"), RenderError);
}

TEST_F(McapWriterTest, ALinkPlantedAtTheTemporaryNameIsRefused) {
  const std::string path = (dir_ / "run.mcap").string();
  fs::create_symlink(dir_ / "victim", path + ".tmp");
  try {
    McapWriter w(path);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_EQ(std::string(e.what()), path + ".tmp: is a symbolic link; refusing to write through it");
  }
  EXPECT_FALSE(fs::exists(dir_ / "victim"));
}

}  // namespace
}  // namespace formation::render
