// A run folder is written as one unit: stopped after any step of the
// writing (as kill -9 would stop it), or failing any write (a full disk),
// the folder holds the complete previous result or the complete new one;
// what a stopped writer leaves beside the folder is removed by the next;
// two writers of one folder never write at once. Files added to a finished
// folder are each the previous version or the new one.
#include "formation/worlds/run_folder.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "formation/worlds/output_file.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"
#include "folder_files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using test::Beside;
using test::Files;
using test::Slurp;
using test::Tree;

Files Snapshot(const fs::path& dir) {
  Files files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename().string()] = Slurp(e.path());
  return files;
}

class RunFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_run_folder_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    world_ = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml");
    world_.duration = 1.0;
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A complete run of `seed` into `out`.
  Files Write(const fs::path& out, std::uint64_t seed, RunFolderWriter::StepHook hook = {},
              std::function<void(RunFolderWriter&)> before_commit = {}) {
    WorldSpec w = world_;
    w.seed = seed;
    RunOptions o;
    o.out_dir = out.string();
    o.progress = false;
    o.after_step = std::move(hook);
    o.before_commit = std::move(before_commit);
    RunWorld(w, o);
    return Tree(out);
  }
  fs::path dir_;
  WorldSpec world_;
};

TEST_F(RunFolder, StoppedAfterAnyStepTheFolderIsTheOldResultOrTheNew) {
  const Files old_result = Write(dir_ / "old", 1), new_result = Write(dir_ / "new", 2);
  ASSERT_NE(old_result, new_result);
  int steps = 0;
  std::vector<std::string> names;
  Write(dir_ / "count", 2, [&](int, std::string_view what) {
    ++steps;
    names.emplace_back(what);
  });
  ASSERT_GE(steps, 8) << "temporary folder, 4 files, flush, exchange, removal, parent";
  const fs::path out = dir_ / "out";
  bool saw_old = false, saw_new = false;
  for (int k = 0; k < steps; ++k) {
    SCOPED_TRACE("stopped after step " + std::to_string(k) + ": " + names[static_cast<std::size_t>(k)]);
    fs::remove_all(out);
    Write(out, 1);
    const pid_t pid = fork();
    if (pid == 0) {  // the writer, stopped dead after step k as by kill -9: no cleanup of any kind
      try {
        Write(out, 2, [k](int step, std::string_view) {
          if (step == k) _exit(0);
        });
      } catch (...) {
      }
      _exit(1);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    const Files now = Snapshot(out);
    EXPECT_TRUE(now == old_result || now == new_result) << now.size() << " files";
    saw_old |= now == old_result;
    saw_new |= now == new_result;
    // The next writer finds what this one left and removes it.
    EXPECT_EQ(Write(out, 2), new_result);
    EXPECT_TRUE(Beside(out).empty()) << Beside(out).front();
  }
  EXPECT_TRUE(saw_old && saw_new);
}

// A file made by path in the temporary folder (as the pictures and run.mcap
// of `formation run --render --mcap` are), stopped after any step, its own
// included: the folder is the old run with its old picture or the new run with its new one.
TEST_F(RunFolder, AFileAddedBeforeTheCommitIsPartOfTheUnit) {
  auto picture = [](std::uint64_t seed) {
    return [seed](RunFolderWriter& out) {
      fs::create_directories(fs::path(out.staging_dir()) / "plots");
      std::ofstream(fs::path(out.staging_dir()) / "plots" / "paths.png") << "paths of seed " << seed;
      out.Add("plots/paths.png");
    };
  };
  const Files old_result = Write(dir_ / "old", 1, {}, picture(1)), new_result = Write(dir_ / "new", 2, {}, picture(2));
  ASSERT_EQ(old_result.at("plots/paths.png"), "paths of seed 1");
  ASSERT_EQ(old_result.size(), 5u);
  const fs::path out = dir_ / "out";
  bool saw_old = false, saw_new = false;
  for (int k = 0;; ++k) {
    SCOPED_TRACE("stopped after step " + std::to_string(k));
    fs::remove_all(out);
    Write(out, 1, {}, picture(1));
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        Write(out, 2, [k](int step, std::string_view) {
          if (step == k) _exit(0);
        }, picture(2));
      } catch (...) {
      }
      _exit(1);  // past the last step
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    if (WEXITSTATUS(status) == 1) break;
    const Files now = Tree(out);
    EXPECT_TRUE(now == old_result || now == new_result) << now.size() << " files";
    saw_old |= now == old_result;
    saw_new |= now == new_result;
    EXPECT_EQ(Write(out, 2, {}, picture(2)), new_result);
    EXPECT_TRUE(Beside(out).empty());
  }
  EXPECT_TRUE(saw_old && saw_new);
}

// Files added to a finished folder (Mode::kAddFiles, as `formation render`
// and `formation export` add theirs): stopped after any step, every file of
// the folder is there, each its old version or its new one, the run's own
// files untouched and nothing temporary inside; the next writer removes what
// the stopped one left beside the folder.
TEST_F(RunFolder, AddedFilesStoppedAfterAnyStepAreEachTheOldOrTheNew) {
  const fs::path out = dir_ / "out";
  auto add = [&out](const std::string& version, RunFolderWriter::StepHook hook) {
    RunFolderWriter w(out.string(), std::move(hook), RunFolderWriter::Mode::kAddFiles);
    w.Write("picture.png", "picture " + version);
    fs::create_directories(fs::path(w.staging_dir()) / "plots");
    std::ofstream(fs::path(w.staging_dir()) / "plots" / "paths.png") << "paths " << version;
    w.Add("plots/paths.png");
    w.Commit();
  };
  Write(out, 1);
  add("old", {});
  const Files old_result = Tree(out);
  Files new_result = old_result;
  new_result["picture.png"] = "picture new";
  new_result["plots/paths.png"] = "paths new";
  bool saw_old = false, saw_new = false, saw_mixed = false;
  for (int k = 0;; ++k) {
    SCOPED_TRACE("stopped after step " + std::to_string(k));
    fs::remove_all(out);
    Write(out, 1);
    add("old", {});
    ASSERT_EQ(Tree(out), old_result);
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        add("new", [k](int step, std::string_view) {
          if (step == k) _exit(0);
        });
      } catch (...) {
      }
      _exit(1);  // past the last step
    }
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    if (WEXITSTATUS(status) == 1) break;
    const Files now = Tree(out);
    ASSERT_EQ(now.size(), old_result.size());  // nothing missing, nothing temporary
    for (const auto& [name, contents] : now) {
      ASSERT_TRUE(old_result.count(name)) << name;
      EXPECT_TRUE(contents == old_result.at(name) || contents == new_result.at(name)) << name << ": " << contents;
    }
    saw_old |= now == old_result;
    saw_new |= now == new_result;
    saw_mixed |= now != old_result && now != new_result;
    add("new", {});
    EXPECT_EQ(Tree(out), new_result);
    EXPECT_TRUE(Beside(out).empty());
  }
  EXPECT_TRUE(saw_old && saw_new && saw_mixed);
}

TEST_F(RunFolder, AddedFilesNeverGoThroughALinkedSubfolder) {
  const fs::path out = dir_ / "out", elsewhere = dir_ / "elsewhere";
  Write(out, 1);
  fs::create_directories(elsewhere);
  fs::create_directory_symlink(elsewhere, out / "plots");
  RunFolderWriter w(out.string(), {}, RunFolderWriter::Mode::kAddFiles);
  EXPECT_THROW(w.Add("plots/paths.png"), std::runtime_error);  // not made
  fs::create_directories(fs::path(w.staging_dir()) / "plots");
  std::ofstream(fs::path(w.staging_dir()) / "plots" / "paths.png") << "paths";
  w.Add("plots/paths.png");
  try {
    w.Commit();
    ADD_FAILURE() << "went through the link";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(out.string() + "/plots: not a folder (a link or a file)"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::is_empty(elsewhere));
}

TEST_F(RunFolder, AFailedWriteAtAnyStepKeepsTheOldResult) {
  const Files old_result = Write(dir_ / "old", 1), new_result = Write(dir_ / "new", 2);
  const fs::path out = dir_ / "out";
  for (int k = 0;; ++k) {
    SCOPED_TRACE("failing at step " + std::to_string(k));
    fs::remove_all(out);
    Write(out, 1);
    bool failed = false;
    try {
      Write(out, 2, [k](int step, std::string_view what) {
        if (step == k) throw std::runtime_error(std::string(what) + ": No space left on device");
      });
    } catch (const std::runtime_error& e) {
      failed = true;
      EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos);
    }
    if (!failed) break;  // past the last step
    const Files now = Snapshot(out);
    EXPECT_TRUE(now == old_result || now == new_result);
    // Until the new result is in place, a failure leaves nothing beside the folder.
    if (now == old_result) {
      EXPECT_TRUE(Beside(out).empty());
    }
  }
}

TEST_F(RunFolder, LeftoversOfAKilledWriterAreRemovedOrPutBack) {
  const fs::path out = dir_ / "out";
  const Files old_result = Write(out, 1);
  // A writer killed mid-way left its temporary folder; one killed on a file
  // system without an atomic exchange, between its two renames, left the
  // previous result aside and no folder.
  fs::create_directories(dir_ / ".out.tmp-99999-0");
  std::ofstream(dir_ / ".out.tmp-99999-0" / "log.csv") << "t\n0\n";
  fs::rename(out, dir_ / ".out.old-99999");
  { RunFolderWriter abandoned(out.string()); }  // takes the lock, cleans up, writes nothing
  EXPECT_EQ(Snapshot(out), old_result);
  EXPECT_TRUE(Beside(out).empty());
}

TEST_F(RunFolder, TwoWritersOfOneFolderNeverWriteAtOnce) {
  const fs::path out = dir_ / "out";
  RunFolderWriter first(out.string());
  try {
    RunFolderWriter second(out.string());
    FAIL() << "a second writer was let in";
  } catch (const RunFolderBusy& e) {
    EXPECT_NE(std::string(e.what()).find(out.string() + ": another formation process is writing this folder"),
              std::string::npos)
        << e.what();
  }
  first.Write("summary.json", "{}\n");
  first.Commit();
  EXPECT_EQ(Snapshot(out), (Files{{"summary.json", "{}\n"}}));
}

TEST_F(RunFolder, OnlyAnEmptyFolderOrARunIsReplaced) {
  fs::create_directories(dir_ / "mine");
  std::ofstream(dir_ / "mine" / "notes.txt") << "x";
  EXPECT_THROW(RunFolderWriter((dir_ / "mine").string()), std::runtime_error);
  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(RunFolderWriter((dir_ / "file").string()), std::runtime_error);
  fs::create_directories(dir_ / "empty");
  RunFolderWriter empty((dir_ / "empty").string());
  empty.Commit();
  EXPECT_TRUE(fs::is_directory(dir_ / "empty"));
  EXPECT_EQ(Slurp(dir_ / "mine" / "notes.txt"), "x");
}

// What is planted at the lock's name, or at a file's temporary name, is never
// written through: a link to a file that does not exist leaves it not
// existing, and the error is one line naming the path.
TEST_F(RunFolder, ALinkFifoOrHardLinkAtAWrittenNameIsRefused) {
  const fs::path victim = dir_ / "victim";
  auto expect_refused = [&](const std::function<void()>& write, const fs::path& at, const std::string& why) {
    try {
      write();
      ADD_FAILURE() << "not refused: " << at;
    } catch (const std::runtime_error& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_NE(message.find(at.string() + ": " + why), std::string::npos) << message;
    }
  };
  fs::create_symlink(victim, dir_ / ".out.lock");
  expect_refused([&] { RunFolderLock lock((dir_ / "out").string()); }, dir_ / ".out.lock",
                 "is a symbolic link; refusing to write through it");
  expect_refused([&] { Write(dir_ / "out", 1); }, dir_ / ".out.lock", "is a symbolic link");
  EXPECT_FALSE(fs::exists(victim));
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  EXPECT_TRUE(fs::is_symlink(dir_ / ".out.lock"));

  // The lock as a FIFO: refused at once (not waiting for a reader), and as a second name of another file.
  ASSERT_EQ(::mkfifo((dir_ / ".fifo.lock").c_str(), 0600), 0);
  expect_refused([&] { RunFolderLock lock((dir_ / "fifo").string()); }, dir_ / ".fifo.lock",
                 "not a regular file; refusing to write to it");
  std::ofstream(dir_ / "precious") << "keep";
  fs::create_hard_link(dir_ / "precious", dir_ / "summary.json.tmp");
  expect_refused([&] { (void)OpenFileForWriting((dir_ / "summary.json.tmp").string()); }, dir_ / "summary.json.tmp",
                 "has other hard links; refusing to write to it");
  EXPECT_EQ(Slurp(dir_ / "precious"), "keep");
}

}  // namespace
}  // namespace formation
