// A run's output folder, written as one unit. Its files are written into a
// fresh temporary folder beside it (PARENT/.NAME.tmp-<pid>-<n>), each
// flushed to disk (fsync), then the folder itself; then one atomic rename
// (an exchange with the previous folder where the file system supports it,
// renameat2 RENAME_EXCHANGE) puts it in place, and the previous result is
// removed. So a reader, or a process killed at any moment, sees the
// complete previous result or the complete new one, never a mix; after the
// writer has returned, a crash of the machine keeps the new one.
//
// An advisory lock (flock on PARENT/.NAME.lock, removed when released) keeps
// two writers of the same folder apart: the second is refused with a
// message saying so.
// Temporary folders of a killed writer are removed by the next writer.
//
// Only a folder that is empty or holds a run (summary.json) is replaced; any
// other existing folder is refused, so that `--out` never wipes unrelated files.
//
// Files added to a finished folder (formation render, formation export) are
// written the same way, into a temporary folder beside it under its lock,
// each flushed to disk; then each is renamed into the folder over the file of
// its name, which stays whole until that rename (Mode::kAddFiles). Killed at
// any moment, each file is its previous version or its new one, and the
// folder holds nothing temporary.
#pragma once

#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace formation {

// Another process holds the folder's lock.
class RunFolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The advisory lock alone, for writers that add files to a finished run
// folder (formation render). Throws RunFolderBusy, or std::runtime_error
// when the lock file cannot be created.
class RunFolderLock {
 public:
  explicit RunFolderLock(const std::string& dir);
  ~RunFolderLock();
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

class RunFolderWriter {
 public:
  // Called after each step of the writing (test seam: a test may stop the
  // process there, or throw to stand for a failed write). `step` counts from 0.
  using StepHook = std::function<void(int step, std::string_view what)>;

  enum class Mode {
    kReplace,   // Commit replaces DIR as a whole (formation run)
    kAddFiles,  // Commit renames each file into DIR, over the one of its name; DIR keeps its other files
  };

  // Takes the lock, removes temporary folders a killed writer left, checks
  // that DIR may be replaced (kReplace) and creates the temporary folder.
  // Throws RunFolderBusy or std::runtime_error ("DIR: ...").
  explicit RunFolderWriter(const std::string& dir, StepHook hook = {}, Mode mode = Mode::kReplace);
  // Not committed: the temporary folder is removed and DIR left as it was.
  ~RunFolderWriter();
  RunFolderWriter(const RunFolderWriter&) = delete;
  RunFolderWriter& operator=(const RunFolderWriter&) = delete;

  // DIR as given, and the path a file will have once committed (for messages).
  const std::string& dir() const { return dir_; }
  std::string FinalPath(const std::string& name) const;

  // A file of the unit, opened for streaming; Close flushes it to disk.
  std::FILE* Open(const std::string& name);
  void Close(const std::string& name);
  // A whole file, written and flushed to disk.
  void Write(const std::string& name, const std::string& contents);
  // The temporary folder, for files made by path (pictures, a video encoder,
  // plots): each, once complete, is handed to Add.
  const std::string& staging_dir() const { return staging_; }
  // A file made at staging_dir()/NAME (NAME relative, e.g. plots/paths.png):
  // flushed to disk and made part of the unit. Throws std::runtime_error
  // when it is not a regular file there.
  void Add(const std::string& name);
  // `message` with the temporary folder's path shown as DIR.
  std::string Shown(std::string message) const;
  // Puts the folder, or with kAddFiles its files, in place (see above).
  // Throws std::runtime_error.
  void Commit();

 private:
  void Step(std::string_view what);
  void Written(const std::string& name);  // a file of the unit is complete
  void CommitFiles();

  Mode mode_;
  std::vector<std::string> files_;  // written or added, in order
  std::string dir_;        // as given
  std::string target_;     // absolute, normalised
  std::string staging_;    // the temporary folder
  std::FILE* open_ = nullptr;
  std::string open_name_;
  StepHook hook_;
  int step_ = 0;
  bool committed_ = false;
  std::unique_ptr<RunFolderLock> lock_;
};

}  // namespace formation
