// H.264 video through the ffmpeg program: raw RGB frames go down a pipe to
//   ffmpeg -f rawvideo -pix_fmt rgb24 -s WxH -r FPS -i - -c:v libx264 -pix_fmt yuv420p
// which writes PATH.tmp; Finish() waits for it and renames the file into
// place, so an interrupted video never looks whole.
#pragma once

#include <string>
#include <sys/types.h>

#include "formation/render/image.h"

namespace formation::render {

struct VideoOptions {
  int width = 1280;
  int height = 720;
  double fps = 30.0;
  std::string ffmpeg = "ffmpeg";  // a program name looked up on PATH, or a path
  int crf = 20;                   // x264 quality (lower: better, larger)
  std::string preset = "veryfast";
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

 private:
  void Abort();

  std::string path_, tmp_path_, log_path_;
  VideoOptions options_;
  int fd_ = -1;
  pid_t pid_ = -1;
  int frames_ = 0;
  bool finished_ = false;
};

}  // namespace formation::render
