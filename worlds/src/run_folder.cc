#include "formation/worlds/run_folder.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <system_error>

#include "formation/worlds/output_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

std::string Reason(int error) { return std::strerror(error); }

// DIR as an absolute path without a trailing separator.
fs::path Target(const std::string& dir) {
  if (dir.empty()) throw std::runtime_error("the output folder is empty (give --out DIR)");
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  if (p == p.root_path() || p.filename() == "..")
    throw std::runtime_error(dir + ": not usable as an output folder (give a folder of its own)");
  return p;
}

// PARENT/.NAME<suffix>
std::string HiddenName(const fs::path& target, const std::string& suffix) {
  std::string name = ".";
  name += target.filename().string();
  name += suffix;
  return name;
}
fs::path Beside(const fs::path& target, const std::string& suffix) {
  return target.parent_path() / HiddenName(target, suffix);
}

void SyncPath(const fs::path& path, const std::string& shown) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(shown + ": cannot open to flush: " + Reason(errno));
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0 && error != EINVAL) throw std::runtime_error(shown + ": cannot flush to disk: " + Reason(error));
}

// Removes what killed writers of `target` left beside it, and puts back a
// previous result that a writer on a file system without RENAME_EXCHANGE
// had renamed aside when it was killed. The caller holds the lock.
void CleanUp(const fs::path& target) {
  std::error_code ec;
  const std::string tmp_prefix = HiddenName(target, ".tmp-");
  const std::string old_prefix = HiddenName(target, ".old-");
  std::vector<fs::path> stale, old;
  for (fs::directory_iterator it(target.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(tmp_prefix, 0) == 0) stale.push_back(it->path());
    if (name.rfind(old_prefix, 0) == 0) old.push_back(it->path());
  }
  if (!fs::exists(target, ec) && !old.empty()) {
    fs::rename(old.back(), target, ec);
    if (!ec) old.pop_back();
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
  for (const fs::path& p : old) fs::remove_all(p, ec);
}

}  // namespace

RunFolderLock::RunFolderLock(const std::string& dir) {
  const fs::path target = Target(dir);
  path_ = Beside(target, ".lock").string();
  // The holder removes the lock file when it is done; a file opened just
  // before that is no longer the lock, so the lock is taken again on the file
  // that is there.
  for (int attempt = 0; attempt < 100; ++attempt) {
    // Never through a link planted at the name (a root run would create its target).
    fd_ = OpenFileForWriting(path_, /*truncate=*/false, /*read_too=*/true);
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      ::close(fd_);
      fd_ = -1;
      if (error == EWOULDBLOCK)
        throw RunFolderBusy(dir + ": another formation process is writing this folder; wait for it to finish, or "
                                  "choose another --out");
      throw std::runtime_error(path_ + ": cannot lock: " + Reason(error));
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      return;
    ::close(fd_);
    fd_ = -1;
  }
  throw std::runtime_error(path_ + ": cannot lock: the lock file keeps changing");
}

RunFolderLock::~RunFolderLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding it (see the constructor)
  ::close(fd_);
}

RunFolderWriter::RunFolderWriter(const std::string& dir, StepHook hook, Mode mode)
    : mode_(mode), dir_(dir), hook_(std::move(hook)) {
  const fs::path target = Target(dir);
  target_ = target.string();
  std::error_code ec;
  if (fs::exists(target, ec) && !fs::is_directory(target, ec))
    throw std::runtime_error(dir + ": exists and is not a folder; choose another --out");
  fs::create_directories(target.parent_path(), ec);
  if (ec) throw std::runtime_error(dir + ": cannot create its parent folder: " + ec.message());
  lock_ = std::make_unique<RunFolderLock>(dir);
  CleanUp(target);
  if (mode_ == Mode::kReplace && fs::is_directory(target, ec) && !fs::is_empty(target, ec) &&
      !fs::exists(target / "summary.json", ec))
    throw std::runtime_error(dir + ": the folder is not empty and holds no run (no summary.json); a run replaces "
                                   "its folder as a whole, so choose a new or empty folder for --out");
  static std::atomic<unsigned> counter{0};
  const fs::path staging = Beside(target, ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  if (::mkdir(staging.c_str(), 0755) != 0)
    throw std::runtime_error(dir + ": cannot create a folder beside it (" + staging.string() + "): " + Reason(errno));
  staging_ = staging.string();
  try {
    Step("temporary folder created");
  } catch (...) {  // no destructor runs for a constructor that throws
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
    throw;
  }
}

RunFolderWriter::~RunFolderWriter() {
  if (open_) std::fclose(open_);
  if (!committed_ && !staging_.empty()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

std::string RunFolderWriter::FinalPath(const std::string& name) const { return (fs::path(dir_) / name).string(); }

void RunFolderWriter::Step(std::string_view what) {
  if (hook_) hook_(step_, what);
  ++step_;
}

std::FILE* RunFolderWriter::Open(const std::string& name) {
  if (open_) throw std::logic_error("RunFolderWriter: one file at a time");
  const std::string path = (fs::path(staging_) / name).string();
  open_ = OpenStreamForWriting(path);
  open_name_ = name;
  return open_;
}

void RunFolderWriter::Close(const std::string& name) {
  if (!open_ || name != open_name_) throw std::logic_error("RunFolderWriter: " + name + " is not open");
  std::FILE* f = open_;
  open_ = nullptr;
  errno = 0;
  const bool flushed = std::fflush(f) == 0;
  int error = errno;
  const bool synced = flushed && ::fsync(::fileno(f)) == 0;
  if (flushed && !synced) error = errno;
  const bool closed = std::fclose(f) == 0;
  if (flushed && synced && !closed) error = errno;
  if (!flushed || !synced || !closed)
    throw std::runtime_error(FinalPath(name) + ": write failed: " + Reason(error ? error : EIO));
  Written(name);
}

void RunFolderWriter::Write(const std::string& name, const std::string& contents) {
  const std::string path = (fs::path(staging_) / name).string();
  const int fd = OpenFileForWriting(path);
  auto fail = [&](int error) {
    ::close(fd);
    throw std::runtime_error(FinalPath(name) + ": write failed: " + Reason(error));
  };
  for (std::size_t done = 0; done < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail(errno);
  if (::close(fd) != 0) throw std::runtime_error(FinalPath(name) + ": write failed: " + Reason(errno));
  Written(name);
}

void RunFolderWriter::Written(const std::string& name) {
  files_.push_back(name);
  Step(name + " written");
}

void RunFolderWriter::Add(const std::string& name) {
  const fs::path relative = fs::path(name).lexically_normal();
  if (relative.empty() || relative.is_absolute() || *relative.begin() == "..")
    throw std::logic_error("RunFolderWriter: " + name + " is not a name inside the folder");
  if (std::find(files_.begin(), files_.end(), relative.string()) != files_.end()) return;
  const fs::path path = fs::path(staging_) / relative;
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const int error = fd < 0 ? errno : EINVAL;
    if (fd >= 0) ::close(fd);
    throw std::runtime_error(FinalPath(relative.string()) + ": not written (" + Reason(error) + ")");
  }
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) throw std::runtime_error(FinalPath(relative.string()) + ": cannot flush to disk: " + Reason(error));
  Written(relative.string());
}

std::string RunFolderWriter::Shown(std::string message) const {
  if (staging_.empty()) return message;
  std::string shown = dir_;
  while (shown.size() > 1 && shown.back() == '/') shown.pop_back();
  for (std::size_t at = message.find(staging_); at != std::string::npos; at = message.find(staging_, at + shown.size()))
    message.replace(at, staging_.size(), shown);
  return message;
}

// Each file renamed into DIR over the one of its name (a subfolder such as
// plots/ made when missing, never followed when it is a link), then DIR's
// folders flushed; the temporary folder goes last.
void RunFolderWriter::CommitFiles() {
  const fs::path target(target_), staging(staging_);
  std::vector<fs::path> folders = {target};
  for (const std::string& name : files_) {
    const fs::path to = target / name;
    fs::path folder = target;
    for (const fs::path& part : fs::path(name).parent_path()) {
      folder /= part;
      struct stat st {};
      if (::lstat(folder.c_str(), &st) != 0 && ::mkdir(folder.c_str(), 0755) != 0 && errno != EEXIST)
        throw std::runtime_error(FinalPath(name) + ": cannot create its folder: " + Reason(errno));
      if (::lstat(folder.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
        throw std::runtime_error((fs::path(dir_) / fs::path(name).parent_path()).string() +
                                 ": not a folder (a link or a file); move it away to write " + name);
      if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
    }
    if (::rename((staging / name).c_str(), to.c_str()) != 0)
      throw std::runtime_error(FinalPath(name) + ": cannot move the new file into place: " + Reason(errno));
    Step(name + " moved into place");
  }
  for (const fs::path& folder : folders) SyncPath(folder, folder.string());
  committed_ = true;
  Step("folder flushed");
  std::error_code ec;
  fs::remove_all(staging, ec);
  Step("temporary folder removed");
}

void RunFolderWriter::Commit() {
  if (open_) throw std::logic_error("RunFolderWriter: " + open_name_ + " is still open");
  const fs::path target(target_), staging(staging_);
  // The subfolders of the unit's files (plots/), then the folder itself.
  std::set<fs::path> subfolders;
  for (const std::string& name : files_)
    for (fs::path folder = fs::path(name).parent_path(); !folder.empty(); folder = folder.parent_path())
      subfolders.insert(folder);
  for (const fs::path& folder : subfolders) SyncPath(staging / folder, FinalPath(folder.string()));
  SyncPath(staging, dir_);
  Step("temporary folder flushed");
  std::error_code ec;
  if (mode_ == Mode::kAddFiles && fs::is_directory(target, ec)) {
    CommitFiles();
    return;
  }
  if (!fs::exists(target, ec)) {
    if (::rename(staging.c_str(), target.c_str()) != 0)
      throw std::runtime_error(dir_ + ": cannot move the finished run into place: " + Reason(errno));
    committed_ = true;
    Step("moved into place");
  } else if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;  // the staging path now holds the previous result
    Step("exchanged with the previous result");
    fs::remove_all(staging, ec);
    Step("previous result removed");
  } else if (errno == EINVAL || errno == ENOSYS || errno == EOPNOTSUPP) {
    // No atomic exchange here: the previous result goes aside first, and
    // the next writer puts it back if this one is killed in between.
    const fs::path old = Beside(target, ".old-" + std::to_string(::getpid()));
    if (::rename(target.c_str(), old.c_str()) != 0)
      throw std::runtime_error(dir_ + ": cannot move the previous run aside: " + Reason(errno));
    Step("previous result moved aside");
    if (::rename(staging.c_str(), target.c_str()) != 0) {
      const int error = errno;
      ::rename(old.c_str(), target.c_str());
      throw std::runtime_error(dir_ + ": cannot move the finished run into place: " + Reason(error));
    }
    committed_ = true;
    Step("moved into place");
    fs::remove_all(old, ec);
    Step("previous result removed");
  } else {
    throw std::runtime_error(dir_ + ": cannot move the finished run into place: " + Reason(errno));
  }
  SyncPath(target.parent_path(), target.parent_path().string());
  Step("parent folder flushed");
}

}  // namespace formation
