#include "internal/files.h"

#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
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

std::string RunRecordPath(const std::string& dir, std::size_t id) {
  return (fs::path(dir) / "runs" / (std::to_string(id) + ".json")).string();
}

std::map<std::size_t, nlohmann::ordered_json> ReadRunRecords(const std::string& dir, const std::string& fingerprint) {
  std::map<std::size_t, nlohmann::ordered_json> records;
  const fs::path runs = fs::path(dir) / "runs";
  std::error_code ec;
  if (!fs::is_directory(runs, ec)) return records;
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
