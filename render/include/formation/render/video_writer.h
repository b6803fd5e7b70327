// H.264 video through the ffmpeg program: raw RGB frames go down a pipe to
//   ffmpeg -f rawvideo -pix_fmt rgb24 -s WxH -r FPS -i - -c:v libx264 -pix_fmt yuv420p
// which writes PATH.tmp; Finish() waits for it and renames the file into
// place, so an interrupted video never looks whole. Write() copies the frame
// into a queue of a few frames that a writer thread feeds to the pipe, so the
// caller draws the next frame while ffmpeg encodes; it blocks only while the
// queue is full.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <sys/types.h>
#include <thread>
#include <vector>

#include "formation/render/image.h"

namespace formation::render {

struct VideoOptions {
  int width = 1280;
  int height = 720;
  double fps = 30.0;
  std::string ffmpeg = "ffmpeg";  // a program name looked up on PATH, or a path
  int crf = 20;                   // x264 quality (lower: better, larger)
  // x264 preset: superfast gave the best quality per processor second at CRF 20
  // (bench/video_settings.sh, BENCHMARKS.md): SSIM 0.996 for 0.7x the CPU of veryfast, files 2x larger.
  std::string preset = "superfast";
  int queue_frames = 4;           // frames held for the writer thread (each width x height x 3 bytes), >= 1
};

// Where `program` would run from ("" when it is not found or not executable).
std::string FindProgram(const std::string& program);

class VideoWriter {
 public:
  // Throws RenderError when ffmpeg cannot be found or started, or an option is bad.
  VideoWriter(const std::string& path, const VideoOptions& options);
  // Without Finish(): ffmpeg is stopped and the temporary file removed.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // The image must have the video's size. Throws RenderError if ffmpeg has died.
  void Write(const Image& frame);
  // Closes the stream, waits for ffmpeg and renames the file into place;
  // throws RenderError with ffmpeg's own message when it failed.
  void Finish();

  int frames() const { return frames_; }
  const std::string& path() const { return path_; }
  // Wall time Write() and Finish() spent waiting for the encoder (a full
  // queue, the end of the stream).
  double wait_seconds() const { return wait_seconds_; }
  // ffmpeg's processor time (user + system, every thread), known after Finish().
  double encoder_cpu_seconds() const { return encoder_cpu_seconds_; }

 private:
  void Abort();
  void Feed();  // the writer thread
  // Stops the writer thread (after the queue when `drain`), closes the pipe and
  // waits for ffmpeg: its exit code.
  int Stop(bool drain);

  std::string path_, tmp_path_, log_path_;
  VideoOptions options_;
  int fd_ = -1;
  pid_t pid_ = -1;
  int frames_ = 0;
  bool finished_ = false;
  double wait_seconds_ = 0.0, encoder_cpu_seconds_ = 0.0;

  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::vector<std::uint8_t>> queue_;  // frames to write, oldest first
  std::vector<std::vector<std::uint8_t>> spare_;  // written frames' buffers, for reuse
  bool closing_ = false;  // no more frames: the writer ends once the queue is empty
  bool failed_ = false;   // a write failed: ffmpeg has gone
  std::thread writer_;
};

}  // namespace formation::render
