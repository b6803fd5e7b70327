#include "internal/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <cstring>
#include <system_error>

#include "formation/worlds/input.h"
#include "formation/worlds/output_file.h"
#include "formation/worlds/world_file.h"

namespace formation::internal {

namespace fs = std::filesystem;

std::optional<std::string> ReadFile(const std::string& path) {
  return TryReadInputFile(path, kMaxRecordBytes, nullptr);
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  static std::atomic<unsigned long long> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  {
    std::FILE* out = OpenStreamForWriting(tmp);
    const bool written = std::fwrite(contents.data(), 1, contents.size(), out) == contents.size();
    if (std::fclose(out) != 0 || !written) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw std::runtime_error(tmp + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error(path + ": cannot move the finished file into place: " + ec.message());
  }
}

std::string RealSubfolder(const std::string& dir, const std::string& sub, bool create) {
  const std::string path = (fs::path(dir) / sub).string();
  if (create) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(WorldError::OneLine(dir + ": cannot create the output folder: " + ec.message()));
    if (::mkdir(path.c_str(), 0755) != 0 && errno != EEXIST)
      throw std::runtime_error(WorldError::OneLine(path + ": cannot create the folder: " + std::strerror(errno)));
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (!create && errno == ENOENT) return path;
    throw std::runtime_error(WorldError::OneLine(path + ": cannot read the folder: " + std::strerror(errno)));
  }
  if (S_ISLNK(st.st_mode))
    throw std::runtime_error(WorldError::OneLine(path + ": is a symbolic link; refusing to write through it"));
  if (!S_ISDIR(st.st_mode))
    throw std::runtime_error(WorldError::OneLine(path + ": is not a folder; refusing to write into it"));
  return path;
}

namespace {

bool Digits(const std::string& s, std::size_t from, std::size_t to) {
  return to > from && s.find_first_not_of("0123456789", from) >= to;
}

// The files of a sweep folder that are written whole through a temporary.
constexpr const char* kWrittenWhole[] = {"sweep.json", "results.csv", "results.schema.json", "summary.md",
                                         "sweep.sbatch", "merge.sbatch"};

}  // namespace

bool IsTemporaryOf(const std::string& name, const std::string& target) {
  std::size_t at = 0;
  if (target.empty()) {
    at = name.find(".json.tmp.");
    if (at == std::string::npos || !Digits(name, 0, at)) return false;
    at += 10;
  } else {
    const std::string prefix = target + ".tmp.";
    if (name.compare(0, prefix.size(), prefix) != 0) return false;
    at = prefix.size();
  }
  const std::size_t dot = name.find('.', at);  // <pid>.<n>
  return dot != std::string::npos && Digits(name, at, dot) && Digits(name, dot + 1, name.size());
}

SweepFolderWriter::SweepFolderWriter(const std::string& dir) {
  const fs::path folder(dir);
  const std::string path = (folder / ".sweep.lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot create the lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
    std::error_code ec;
    for (const fs::path& sub : {folder, folder / "runs"}) {
      if (sub != folder && !fs::is_directory(fs::symlink_status(sub, ec))) continue;  // never through a link
      for (fs::directory_iterator it(sub, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        bool ours = sub != folder && IsTemporaryOf(name, "");
        for (const char* target : kWrittenWhole) ours = ours || (sub == folder && IsTemporaryOf(name, target));
        std::error_code ignored;
        if (ours) fs::remove(it->path(), ignored);
      }
    }
  }
  // Shared from here on: the other writers of the folder write at once.
  ::flock(fd_, LOCK_SH);
}

SweepFolderWriter::~SweepFolderWriter() {
  if (fd_ >= 0) ::close(fd_);
}

std::string RunRecordPath(const std::string& dir, std::size_t id) {
  return (fs::path(dir) / "runs" / (std::to_string(id) + ".json")).string();
}

std::map<std::size_t, nlohmann::ordered_json> ReadRunRecords(const std::string& dir, const std::string& fingerprint) {
  std::map<std::size_t, nlohmann::ordered_json> records;
  const fs::path runs = fs::path(dir) / "runs";
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(runs, ec);
  if (fs::is_symlink(status))
    throw std::runtime_error(WorldError::OneLine(runs.string() + ": is a symbolic link; refusing to read through it"));
  if (!fs::is_directory(status)) return records;
  for (const fs::directory_entry& entry : fs::directory_iterator(runs)) {
    const std::string name = entry.path().filename().string();
    if (name.size() < 6 || name.substr(name.size() - 5) != ".json") continue;
    const std::string stem = name.substr(0, name.size() - 5);
    if (stem.empty() || stem.find_first_not_of("0123456789") != std::string::npos) continue;
    std::size_t id = 0;  // a name of more digits than an id can hold is no record of ours
    if (std::from_chars(stem.data(), stem.data() + stem.size(), id).ec != std::errc()) continue;
    const auto text = ReadFile(entry.path().string());
    if (!text) continue;
    nlohmann::ordered_json record = nlohmann::ordered_json::parse(*text, nullptr, /*allow_exceptions=*/false);
    if (record.is_discarded() || !record.is_object() || !record.contains("id") || !record.contains("sweep")) continue;
    if (record["sweep"] != fingerprint)
      throw WorldError(entry.path().string() + ": a run of another sweep (fingerprint " +
                       record["sweep"].dump() + ", this sweep: \"" + fingerprint + "\")");
    if (record["id"] != id) continue;
    records.emplace(id, std::move(record));
  }
  return records;
}

nlohmann::ordered_json ReadSweepMetadata(const std::string& dir) {
  const std::string path = (fs::path(dir) / "sweep.json").string();
  const auto text = ReadFile(path);
  if (!text) throw WorldError(dir + ": not a sweep folder (no sweep.json)");
  nlohmann::ordered_json meta = nlohmann::ordered_json::parse(*text, nullptr, false);
  if (meta.is_discarded() || !meta.is_object() || !meta.contains("fingerprint"))
    throw WorldError(path + ": not a sweep description");
  return meta;
}

nlohmann::ordered_json Comparable(nlohmann::ordered_json record) {
  record.erase("wall_seconds");
  return record;
}

}  // namespace formation::internal
