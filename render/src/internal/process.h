// Starting helper programs (ffmpeg, python3) without a shell, feeding them
// through a pipe and collecting what they print on failure.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace formation::render::internal {

struct Child {
  pid_t pid = -1;
  int stdin_fd = -1;  // the write end of the child's stdin, when asked for (close-on-exec)
};

// Runs argv[0] (a path) with argv; its stdout and stderr go to `output_path`
// (or /dev/null when empty). With `pipe_stdin`, returns the write end of its
// stdin; otherwise stdin is /dev/null. Throws RenderError when it cannot start.
Child Spawn(const std::vector<std::string>& argv, bool pipe_stdin, const std::string& output_path);

// Waits for the child: its exit code, or 128 + signal when it was killed.
// With `cpu_seconds`, also the processor time it used (user + system, its
// own and its waited-for children's).
int Wait(pid_t pid, double* cpu_seconds = nullptr);

// Writes everything; false when the reader has gone (no SIGPIPE is raised).
bool WriteAll(int fd, const void* data, std::size_t size);

// The file's contents, at most `limit` bytes from its end ("" when unreadable).
std::string ReadTail(const std::string& path, std::size_t limit = 4000);

}  // namespace formation::render::internal
