// Video through ffmpeg: the file has the frames written, at the frame rate
// asked, in H.264; no half-written file is left when a video is abandoned;
// and without ffmpeg the error says what to install.
#include "formation/render/video_writer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>
#include <sstream>

#include "formation/render/render_error.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("formation_render_video_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// ffprobe's key=value report of the first video stream and the container.
std::map<std::string, std::string> Probe(const std::string& path) {
  const std::string command =
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,width,height,pix_fmt,nb_read_frames,avg_frame_rate:format=duration "
      "-of default=noprint_wrappers=1 '" + path + "' 2>&1";
  std::map<std::string, std::string> out;
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char line[512];
  while (std::fgets(line, sizeof line, pipe)) {
    std::string s(line);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    const auto eq = s.find('=');
    if (eq != std::string::npos) out[s.substr(0, eq)] = s.substr(eq + 1);
  }
  pclose(pipe);
  return out;
}

Image Frame(int w, int h, int k) {
  Image im(w, h);
  for (std::size_t i = 0; i < im.rgb.size(); i += 3) {
    im.rgb[i] = static_cast<std::uint8_t>(k * 8), im.rgb[i + 1] = 100, im.rgb[i + 2] = static_cast<std::uint8_t>(255 - k * 8);
  }
  return im;
}

bool HaveFfmpeg() { return !FindProgram("ffmpeg").empty() && !FindProgram("ffprobe").empty(); }

TEST(VideoWriter, HasTheFramesWrittenAtTheFrameRate) {
  if (!HaveFfmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed (the video is then skipped, see log_replay.h)";
  const fs::path dir = TempDir("frames");
  const std::string path = (dir / "v.mp4").string();
  VideoOptions o;
  o.width = 160;
  o.height = 96;
  o.fps = 12.0;
  {
    VideoWriter video(path, o);
    for (int k = 0; k < 30; ++k) video.Write(Frame(160, 96, k));
    EXPECT_FALSE(fs::exists(path));  // only the temporary file until Finish
    video.Finish();
    EXPECT_EQ(video.frames(), 30);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const auto p = Probe(path);
  EXPECT_EQ(p.at("codec_name"), "h264");
  EXPECT_EQ(p.at("pix_fmt"), "yuv420p");
  EXPECT_EQ(p.at("width"), "160");
  EXPECT_EQ(p.at("height"), "96");
  EXPECT_EQ(p.at("nb_read_frames"), "30");
  EXPECT_EQ(p.at("avg_frame_rate"), "12/1");
  EXPECT_NEAR(std::stod(p.at("duration")), 30.0 / 12.0, 0.01);
  fs::remove_all(dir);
}

TEST(VideoWriter, AnAbandonedVideoLeavesNoFile) {
  if (!HaveFfmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  const fs::path dir = TempDir("abandoned");
  const std::string path = (dir / "v.mp4").string();
  VideoOptions o;
  o.width = 64;
  o.height = 64;
  {
    VideoWriter video(path, o);
    video.Write(Frame(64, 64, 1));
    EXPECT_THROW(video.Write(Frame(32, 32, 1)), RenderError);  // wrong size
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir)) << "left behind: " << fs::directory_iterator(dir)->path();
  fs::remove_all(dir);
}

TEST(VideoWriter, MissingFfmpegIsAClearError) {
  const fs::path dir = TempDir("missing");
  VideoOptions o;
  o.ffmpeg = "/nonexistent/bin/ffmpeg";
  try {
    VideoWriter video((dir / "v.mp4").string(), o);
    FAIL() << "expected a RenderError";
  } catch (const RenderError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ffmpeg"), std::string::npos) << what;
    EXPECT_NE(what.find("install"), std::string::npos) << what;
  }
  o.ffmpeg = "no-such-ffmpeg-program";
  EXPECT_THROW(VideoWriter((dir / "v.mp4").string(), o), RenderError);
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(VideoWriter, RejectsSizesH264CannotTake) {
  VideoOptions o;
  o.width = 161;  // yuv420p needs even sizes
  EXPECT_THROW(VideoWriter("/tmp/formation_never.mp4", o), RenderError);
  o.width = 160;
  o.fps = 0.0;
  EXPECT_THROW(VideoWriter("/tmp/formation_never.mp4", o), RenderError);
}

TEST(FindProgram, FindsOnPathOrByPath) {
  EXPECT_EQ(FindProgram("/bin/sh"), "/bin/sh");
  EXPECT_FALSE(FindProgram("sh").empty());
  EXPECT_EQ(FindProgram("/nonexistent/sh"), "");
  EXPECT_EQ(FindProgram("no-such-program-anywhere"), "");
}

}  // namespace
}  // namespace formation::render

namespace formation::render {
namespace {

// The frames reach the encoder whole and in order through the writer
// thread's queue (its buffers are reused): decoded back, frame k has the
// colour it was written with; the encoder's processor time is reported.
TEST(VideoWriter, FramesGoThroughTheQueueWholeAndInOrder) {
  if (!HaveFfmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  const fs::path dir = TempDir("order");
  const std::string path = (dir / "v.mp4").string();
  VideoOptions o;
  o.width = 64;
  o.height = 48;
  o.queue_frames = 2;
  constexpr int kFrames = 30;
  {
    VideoWriter video(path, o);
    for (int k = 0; k < kFrames; ++k) video.Write(Frame(64, 48, k));
    video.Finish();
    EXPECT_GT(video.encoder_cpu_seconds(), 0.0);
    EXPECT_GE(video.wait_seconds(), 0.0);
  }
  const std::string command = "ffmpeg -v error -i '" + path + "' -f rawvideo -pix_fmt rgb24 - 2>/dev/null";
  std::FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::vector<unsigned char> frame(64 * 48 * 3);
  int k = 0;
  while (std::fread(frame.data(), 1, frame.size(), pipe) == frame.size()) {
    const std::size_t centre = (24 * 64 + 32) * 3;
    EXPECT_NEAR(frame[centre], k * 8, 6) << "frame " << k;        // red rises with k
    EXPECT_NEAR(frame[centre + 2], 255 - k * 8, 6) << "frame " << k;  // blue falls
    ++k;
  }
  pclose(pipe);
  EXPECT_EQ(k, kFrames);
  fs::remove_all(dir);
}

// An encoder that stops reading mid-stream: Write or Finish says so with the
// encoder's own message, and no video file is left.
TEST(VideoWriter, AnEncoderThatDiesMidStreamIsAnErrorWithItsMessage) {
  const fs::path dir = TempDir("dies");
  const fs::path fake = dir / "ffmpeg";
  {
    std::ofstream script(fake);
    script << "#!/bin/sh\nhead -c 20000 >/dev/null\necho 'No space left on device' >&2\nexit 1\n";
  }
  fs::permissions(fake, fs::perms::owner_all);
  VideoOptions o;
  o.width = 64;
  o.height = 48;
  o.ffmpeg = fake.string();
  const std::string path = (dir / "v.mp4").string();
  std::string message;
  try {
    VideoWriter video(path, o);
    for (int k = 0; k < 200; ++k) video.Write(Frame(64, 48, k % 30));
    video.Finish();
  } catch (const RenderError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  fs::remove_all(dir);
}

TEST(VideoWriter, AQueueOfNoFramesIsRejected) {
  VideoOptions o;
  o.queue_frames = 0;
  EXPECT_THROW(VideoWriter("/tmp/formation_never.mp4", o), RenderError);
}

}  // namespace
}  // namespace formation::render
