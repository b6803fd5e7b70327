#include "formation/worlds/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "formation/worlds/world_file.h"

namespace formation {
namespace {

[[noreturn]] void Refuse(const std::string& path, const std::string& what) {
  throw std::runtime_error(WorldError::OneLine(path + ": " + what));
}

}  // namespace

int OpenFileForWriting(const std::string& path, bool truncate, bool read_too) {
  // No O_TRUNC here: nothing changes before the checks below. O_NONBLOCK: a
  // FIFO at the path would otherwise wait for a reader.
  const int fd = ::open(path.c_str(), (read_too ? O_RDWR : O_WRONLY) | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC,
                        0644);
  if (fd < 0) {
    const int error = errno;
    struct stat link {};
    if (error == ELOOP || (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)))
      Refuse(path, "is a symbolic link; refusing to write through it");
    Refuse(path, std::string("cannot open for writing: ") + std::strerror(error));
  }
  struct stat opened {};
  std::string problem;
  if (::fstat(fd, &opened) != 0) problem = std::string("cannot open for writing: ") + std::strerror(errno);
  else if (!S_ISREG(opened.st_mode)) problem = "not a regular file; refusing to write to it";
  else if (opened.st_nlink > 1) problem = "has other hard links; refusing to write to it";
  else if (::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK) != 0 || (truncate && ::ftruncate(fd, 0) != 0))
    problem = std::string("cannot open for writing: ") + std::strerror(errno);
  if (!problem.empty()) {
    ::close(fd);
    Refuse(path, problem);
  }
  return fd;
}

std::FILE* OpenStreamForWriting(const std::string& path) {
  const int fd = OpenFileForWriting(path);
  std::FILE* file = ::fdopen(fd, "wb");
  if (!file) {
    const int error = errno;
    ::close(fd);
    Refuse(path, std::string("cannot open for writing: ") + std::strerror(error));
  }
  return file;
}

}  // namespace formation
