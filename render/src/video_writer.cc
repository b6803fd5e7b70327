#include "formation/render/video_writer.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "formation/render/render_error.h"
#include "formation/worlds/output_file.h"
#include "internal/process.h"

namespace formation::render {

std::string FindProgram(const std::string& program) {
  auto runnable = [](const std::string& p) {
    struct stat st{};
    return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(p.c_str(), X_OK) == 0;
  };
  if (program.empty()) return "";
  if (program.find('/') != std::string::npos) return runnable(program) ? program : "";
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path && *path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + program;
    if (runnable(candidate)) return candidate;
  }
  return "";
}

VideoWriter::VideoWriter(const std::string& path, const VideoOptions& options)
    : path_(path), tmp_path_(path + ".tmp"), log_path_(path + ".ffmpeg.log"), options_(options) {
  if (options.width <= 0 || options.height <= 0 || options.width % 2 || options.height % 2)
    throw RenderError(path + ": video size " + std::to_string(options.width) + "x" +
                      std::to_string(options.height) + ": expected positive, even width and height (yuv420p)");
  if (!(options.fps > 0.0) || !std::isfinite(options.fps))
    throw RenderError(path + ": video frame rate must be > 0");
  if (options.queue_frames < 1) throw RenderError(path + ": the video's frame queue must hold at least 1 frame");
  const std::string ffmpeg = FindProgram(options.ffmpeg);
  if (ffmpeg.empty())
    throw RenderError("video needs the ffmpeg program, which was not found (looked for '" + options.ffmpeg +
                      "'" + (options.ffmpeg.find('/') == std::string::npos ? " on PATH" : "") +
                      "): install the Debian package ffmpeg (scripts/setup.sh does), or render without video");
  char fps[32], size[32];
  std::snprintf(fps, sizeof fps, "%.6g", options.fps);
  std::snprintf(size, sizeof size, "%dx%d", options.width, options.height);
  const std::vector<std::string> argv = {
      ffmpeg, "-hide_banner", "-loglevel", "error", "-y",
      "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", size, "-r", fps, "-i", "-",
      "-c:v", "libx264", "-preset", options.preset, "-crf", std::to_string(options.crf),
      "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4", tmp_path_};
  // ffmpeg follows links: the file it writes is first made here, a regular
  // file of ours (a link planted at the name is refused).
  try {
    ::close(OpenFileForWriting(tmp_path_));
  } catch (const std::runtime_error& e) {
    throw RenderError(e.what());
  }
  const internal::Child child = internal::Spawn(argv, /*pipe_stdin=*/true, log_path_);
  pid_ = child.pid;
  fd_ = child.stdin_fd;
  // A larger pipe (best effort, up to the system's pipe-max-size) lets ffmpeg
  // read more of a frame per wake-up.
  (void)fcntl(fd_, F_SETPIPE_SZ, 1 << 20);
  writer_ = std::thread(&VideoWriter::Feed, this);
}

VideoWriter::~VideoWriter() {
  if (!finished_) Abort();
}

void VideoWriter::Feed() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return !queue_.empty() || closing_; });
    if (queue_.empty() || failed_) break;  // closing, and nothing left to write
    std::vector<std::uint8_t> frame = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    const bool ok = internal::WriteAll(fd_, frame.data(), frame.size());
    lock.lock();
    spare_.push_back(std::move(frame));
    if (!ok) failed_ = true;
    changed_.notify_all();
    if (!ok) break;
  }
}

int VideoWriter::Stop(bool drain) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
    if (!drain) queue_.clear();
  }
  changed_.notify_all();
  // Without draining, ffmpeg goes first: a write blocked in the pipe then fails.
  if (!drain && pid_ > 0) kill(pid_, SIGKILL);
  if (writer_.joinable()) writer_.join();
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  int code = 0;
  if (pid_ > 0) code = internal::Wait(pid_, &encoder_cpu_seconds_);
  pid_ = -1;
  return code;
}

void VideoWriter::Abort() {
  Stop(/*drain=*/false);
  std::error_code ec;
  std::filesystem::remove(tmp_path_, ec);
  std::filesystem::remove(log_path_, ec);
  finished_ = true;
}

void VideoWriter::Write(const Image& frame) {
  if (finished_) throw RenderError(path_ + ": the video is already finished");
  if (frame.width != options_.width || frame.height != options_.height)
    throw RenderError(path_ + ": frame of " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                      " in a video of " + std::to_string(options_.width) + "x" + std::to_string(options_.height));
  std::unique_lock<std::mutex> lock(mutex_);
  if (queue_.size() >= static_cast<std::size_t>(options_.queue_frames) && !failed_) {
    const auto t0 = std::chrono::steady_clock::now();
    changed_.wait(lock, [&] { return queue_.size() < static_cast<std::size_t>(options_.queue_frames) || failed_; });
    wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (failed_) {
    lock.unlock();
    const int code = Stop(/*drain=*/false);
    const std::string log = internal::ReadTail(log_path_);
    Abort();
    throw RenderError(path_ + ": ffmpeg stopped (exit " + std::to_string(code) + ")" +
                      (log.empty() ? "" : ": " + log));
  }
  std::vector<std::uint8_t> buffer;
  if (!spare_.empty()) {
    buffer = std::move(spare_.back());
    spare_.pop_back();
  }
  lock.unlock();
  buffer.assign(frame.rgb.begin(), frame.rgb.end());  // the copy, outside the lock
  lock.lock();
  queue_.push_back(std::move(buffer));
  lock.unlock();
  changed_.notify_all();
  ++frames_;
}

void VideoWriter::Finish() {
  if (finished_) return;
  const auto t0 = std::chrono::steady_clock::now();
  const int code = Stop(/*drain=*/true);
  wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bool failed = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    failed = failed_;
  }
  if (code != 0 || failed || frames_ == 0) {
    const std::string log = internal::ReadTail(log_path_);
    Abort();
    throw RenderError(path_ + (frames_ == 0 ? ": no frames were written"
                                            : code != 0 ? ": ffmpeg failed (exit " + std::to_string(code) + ")"
                                                        : ": ffmpeg stopped reading frames") +
                      (log.empty() ? "" : ": " + log));
  }
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) {
    Abort();
    throw RenderError(path_ + ": cannot move the finished video into place: " + ec.message());
  }
  std::filesystem::remove(log_path_, ec);
  finished_ = true;
}

}  // namespace formation::render
