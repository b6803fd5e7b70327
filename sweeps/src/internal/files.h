// Files of a sweep folder: whole-file reads, atomic writes, run records.
#pragma once

#include <cstddef>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace formation::internal {

// A run record or sweep.json: at most 64 MiB.
inline constexpr std::size_t kMaxRecordBytes = std::size_t{64} << 20;

// The bytes of a regular file of at most kMaxRecordBytes, or nullopt when it
// cannot be read (missing, not a regular file, larger).
std::optional<std::string> ReadFile(const std::string& path);

// Writes through a temporary file unique to this process and call
// (PATH.tmp.<pid>.<n>), then renames it over PATH: readers see the old file
// or the new one, never part of one, even when several processes write the
// same PATH at once.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// DIR/SUB (runs/, logs/, slurm/, shards/), created when missing and `create`
// (DIR with it), checked to be a real folder: a symbolic link there, or a
// file, is refused ("DIR/SUB: is a symbolic link; refusing to write through
// it"), so that nothing is written into or removed from where it points.
// Returns DIR/SUB.
std::string RealSubfolder(const std::string& dir, const std::string& sub, bool create = true);

// Whether `name` is a temporary file WriteFileAtomic made for `target`
// (TARGET.tmp.<pid>.<n>); an empty target stands for any run record
// (<id>.json).
bool IsTemporaryOf(const std::string& name, const std::string& target);

// While it lives, this process is one of the writers of sweep folder DIR (a
// shared flock on DIR/.sweep.lock, a file that stays). When no other process
// is (the lock could first be taken exclusively), it removes the temporary
// files that killed writers left in DIR and DIR/runs/. On a file system
// without flock it removes nothing and writes on.
class SweepFolderWriter {
 public:
  explicit SweepFolderWriter(const std::string& dir);
  ~SweepFolderWriter();
  SweepFolderWriter(const SweepFolderWriter&) = delete;
  SweepFolderWriter& operator=(const SweepFolderWriter&) = delete;

 private:
  int fd_ = -1;
};

// DIR/runs/<id>.json for a run id.
std::string RunRecordPath(const std::string& dir, std::size_t id);

// The run records in DIR/runs/ by id. A file that is not valid JSON (left
// by a disk failure, say) is skipped, as if the run had not finished; a
// record of another sweep (fingerprint) is an error.
std::map<std::size_t, nlohmann::ordered_json> ReadRunRecords(const std::string& dir, const std::string& fingerprint);

// DIR/sweep.json, or throws WorldError when DIR is not a sweep folder.
nlohmann::ordered_json ReadSweepMetadata(const std::string& dir);

// A record without what may differ between two runs of the same id (wall time).
nlohmann::ordered_json Comparable(nlohmann::ordered_json record);

}  // namespace formation::internal
