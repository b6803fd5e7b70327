#include "internal/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "formation/robots/robot_model.h"

namespace formation::internal {
namespace {

namespace fs = std::filesystem;

const char* Kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// An open descriptor, checked; closed when it goes.
class CheckedFile {
 public:
  CheckedFile(const std::string& path, std::size_t max_bytes, const char* what) {
    // O_NONBLOCK: opening a FIFO without a writer must not wait.
    fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) {
      const int e = errno;
      throw RobotError(path + ": cannot open " + what + " file: " + std::strerror(e));
    }
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
      const int e = errno;
      ::close(fd_);
      throw RobotError(path + ": cannot read " + what + " file: " + std::strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
      ::close(fd_);
      throw RobotError(path + ": is " + Kind(st.st_mode) + ", not a " + what + " file: give the path of a regular file");
    }
    if (static_cast<unsigned long long>(st.st_size) > max_bytes) {
      ::close(fd_);
      throw RobotError(path + ": " + what + " file of " + Bytes(static_cast<std::size_t>(st.st_size)) +
                       " is larger than the limit of " + Bytes(max_bytes));
    }
  }
  ~CheckedFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  CheckedFile(const CheckedFile&) = delete;
  CheckedFile& operator=(const CheckedFile&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace

void CheckRegularFile(const std::string& path, std::size_t max_bytes, const char* what) {
  CheckedFile file(path, max_bytes, what);
}

std::string ReadRegularFile(const std::string& path, std::size_t max_bytes, const char* what) {
  CheckedFile file(path, max_bytes, what);
  // The descriptor is non-blocking, which a regular file ignores.
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(file.fd(), buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      throw RobotError(path + ": cannot read " + what + " file: " + std::strerror(e));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes)
      throw RobotError(path + ": " + what + " file is larger than the limit of " + Bytes(max_bytes));
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

std::string RealPath(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path, ec).lexically_normal();
  return p.lexically_normal().string();
}

bool InsideFolders(const std::string& path, const std::vector<std::string>& folders) {
  const fs::path p = RealPath(path);
  for (const std::string& folder : folders) {
    const fs::path f = RealPath(folder);
    auto fi = f.begin(), pi = p.begin();
    for (; fi != f.end() && pi != p.end() && *fi == *pi; ++fi, ++pi) {
    }
    // A trailing separator leaves an empty last element.
    if (fi == f.end() || (std::next(fi) == f.end() && fi->empty())) return true;
  }
  return false;
}

std::string Bytes(std::size_t n) {
  std::ostringstream out;
  out.precision(3);
  if (n >= (1u << 20)) out << static_cast<double>(n) / (1u << 20) << " MiB";
  else if (n >= (1u << 10)) out << static_cast<double>(n) / (1u << 10) << " KiB";
  else out << n << " bytes";
  return out.str();
}

}  // namespace formation::internal
