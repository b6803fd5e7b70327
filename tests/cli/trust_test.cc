// What a world file from someone else cannot make `formation` do unless its
// user says so on the command line or in the environment: load the shared
// libraries its `plugins:` names (a library's constructor runs the moment it
// is loaded), or read URDFs and meshes outside its own folder.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

std::size_t Lines(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

class Trust : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("trust_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    dir_ = fs::canonical(dir_);
    mark_ = dir_ / "plugin_was_loaded";
  }

  // `formation ARGS` in dir_, without the user's plugin and folder variables
  // unless `env` sets them; the test plugin marks mark_ when it is loaded.
  Result Formation(const std::string& args, const std::string& env = "") const {
    const std::string command = "cd '" + dir_.string() + "' && env -u FORMATION_PLUGIN_PATH -u FORMATION_ALLOW_FOLDERS " +
                                "FORMATION_TEST_PLUGIN_MARK='" + mark_.string() + "' " + env + " " +
                                std::string(FORMATION_CLI) + " " + args + " 2>&1 </dev/null";
    Result r;
    std::FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return r;
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.output.append(buffer, n);
    const int status = pclose(pipe);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
  }

  // A kinematic world whose follower runs the test plugin's law.
  static std::string PluginWorld(const std::string& entry, const std::string& extra = "") {
    return "plugins: [" + entry + "]\nduration: 1\n" + extra +
           "robots:\n"
           "  - {name: a, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}\n"
           "  - {name: b, pose: [-0.5, 0, 0], d: 0.05, sensor: {rate: 50}}\n"
           "formation:\n"
           "  - {follower: b, leader: a, desired: {l: 0.5, psi: pi}, controller: {type: plugin_mark}}\n";
  }

  // The test plugin beside a world, as a stranger would send it: w/lib/marks_file.so.
  fs::path PluginBesideWorld() const {
    const fs::path lib = dir_ / "w" / "lib" / "marks_file.so";
    fs::create_directories(lib.parent_path());
    fs::copy_file(TEST_PLUGIN_MARKS_FILE, lib, fs::copy_options::overwrite_existing);
    return fs::canonical(lib);
  }

  // A Bullet world in w/ with one burger whose URDF is `urdf` (relative to w/).
  static std::string BulletWorld(const std::string& urdf, const std::string& top) {
    return "engine: bullet\ncontrol_rate: 100\nduration: 0.1\nlog_rate: 50\n" + top +
           "robots:\n"
           "  - {name: r1, urdf: " + urdf + ", drive: {wheel_effort: 1.4}, pose: [0, 0, 0],\n"
           "     trajectory: {type: constant, v: 0.1}}\n";
  }

  // The shipped burger's URDF text, its meshes named `mesh_prefix` + meshes/...
  static std::string BurgerUrdf(const std::string& mesh_prefix) {
    return Replace(Slurp(fs::path(FORMATION_SOURCE_DIR) / "robots/turtlebot3/urdf/turtlebot3_burger.urdf"),
                   "package://turtlebot3_description/", mesh_prefix);
  }

  // A copy of the burger's package outside the world's folder: dir_/outside/tb3.
  fs::path OutsidePackage() const {
    const fs::path out = dir_ / "outside" / "tb3";
    fs::create_directories(out);
    fs::copy(fs::path(FORMATION_SOURCE_DIR) / "robots/turtlebot3/meshes", out / "meshes", fs::copy_options::recursive);
    return fs::canonical(out);
  }

  // Refused: exit 1, one line naming the file, the key and the flag.
  void ExpectRefused(const Result& r, const std::string& where, const std::string& flag) const {
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_EQ(Lines(r.output), 1u) << r.output;
    EXPECT_NE(r.output.find(where), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(flag), std::string::npos) << r.output;
  }

  fs::path dir_;
  fs::path mark_;
};

TEST_F(Trust, AWorldsPluginIsNeverLoadedWithoutAllowPlugins) {
  const fs::path lib = PluginBesideWorld();
  Write(dir_ / "w" / "world.yaml", PluginWorld("lib/marks_file.so"));
  const std::string refusal = "w/world.yaml:1: plugins: would load plugin " + lib.string();
  ExpectRefused(Formation("check w/world.yaml"), refusal, "pass --allow-plugins");
  ExpectRefused(Formation("run w/world.yaml --quiet --out out"), refusal, "pass --allow-plugins");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // An absolute path is no different.
  Write(dir_ / "abs.yaml", PluginWorld(lib.string()));
  ExpectRefused(Formation("check abs.yaml"), "abs.yaml:1: plugins: would load plugin " + lib.string(),
                "pass --allow-plugins");
  // A sweep's dry run checks its base world as a run would, and loads nothing.
  Write(dir_ / "s.yaml", "base: w/world.yaml\naxes:\n  - name: v\n    path: robots[0].trajectory.v\n"
                         "    values: [0.1, 0.2]\n");
  ExpectRefused(Formation("sweep s.yaml --dry-run"), refusal, "pass --allow-plugins");
  ExpectRefused(Formation("sweep s.yaml --dry-run --allow-large"), refusal, "pass --allow-plugins");
  const Result dry = Formation("sweep s.yaml --dry-run --allow-plugins");
  EXPECT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_EQ(dry.output.find("loading plugin"), std::string::npos) << dry.output;
  ExpectRefused(Formation("sweep s.yaml --out sweep --quiet"), refusal, "pass --allow-plugins");
  // A run folder whose world.yaml names the plugin: export draws it without loading anything.
  Write(dir_ / "plain.yaml", Replace(Replace(PluginWorld("x"), "plugins: [x]\n", ""), "plugin_mark", "first_order"));
  const Result plain = Formation("run plain.yaml --quiet --out run");
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  Write(dir_ / "run" / "world.yaml", PluginWorld(lib.string()));
  const Result exported = Formation("export run --mcap --quiet");
  EXPECT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_TRUE(fs::exists(dir_ / "run" / "run.mcap"));
  EXPECT_FALSE(fs::exists(mark_)) << "the plugin's constructor ran";
}

TEST_F(Trust, WithAllowPluginsOrOnThePluginPathItIsLoadedAndAnnounced) {
  const fs::path lib = PluginBesideWorld();
  Write(dir_ / "w" / "world.yaml", PluginWorld("lib/marks_file.so"));
  const Result checked = Formation("check w/world.yaml --allow-plugins");
  EXPECT_EQ(checked.exit_code, 0) << checked.output;
  EXPECT_NE(checked.output.find("formation: loading plugin " + lib.string() + "\n"), std::string::npos)
      << checked.output;
  EXPECT_TRUE(fs::exists(mark_));
  fs::remove(mark_);
  // A library the user put on FORMATION_PLUGIN_PATH is theirs: no flag needed.
  const Result on_path = Formation("run w/world.yaml --quiet --out out",
                                   "FORMATION_PLUGIN_PATH='" + lib.parent_path().string() + "'");
  EXPECT_EQ(on_path.exit_code, 0) << on_path.output;
  EXPECT_NE(on_path.output.find("formation: loading plugin " + lib.string()), std::string::npos) << on_path.output;
  EXPECT_TRUE(fs::exists(mark_));
  // The run folder's world.yaml says how to repeat it.
  EXPECT_NE(Slurp(dir_ / "out" / "world.yaml").find("--allow-plugins"), std::string::npos);
}

TEST_F(Trust, AnInvalidWorldOrAnEntryLeavingItsFolderLoadsNothingEvenWithTheFlag) {
  PluginBesideWorld();
  // The rest of the file is checked before any library is loaded.
  Write(dir_ / "w" / "bad.yaml", PluginWorld("lib/marks_file.so", "log_rate: -5\n"));
  const Result bad = Formation("check w/bad.yaml --allow-plugins");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("w/bad.yaml:3: log_rate:"), std::string::npos) << bad.output;
  Write(dir_ / "w" / "bad_link.yaml",
        Replace(PluginWorld("lib/marks_file.so"), "desired: {l: 0.5, psi: pi}", "desired: {l: 0.5, psi: pi, x: 1}"));
  const Result bad_link = Formation("check w/bad_link.yaml --allow-plugins");
  EXPECT_EQ(bad_link.exit_code, 1) << bad_link.output;
  // A relative entry resolves inside the world's folder only.
  Write(dir_ / "v" / "world.yaml", PluginWorld("../w/lib/marks_file.so"));
  ExpectRefused(Formation("check v/world.yaml --allow-plugins"), "v/world.yaml:1: plugins: plugin '../w/lib/marks_file.so' is ",
                "outside the world file's folder");
  fs::create_directories(dir_ / "u");
  fs::create_directory_symlink(dir_ / "w" / "lib", dir_ / "u" / "lib");
  Write(dir_ / "u" / "world.yaml", PluginWorld("lib/marks_file.so"));
  ExpectRefused(Formation("check u/world.yaml --allow-plugins"), "u/world.yaml:1: plugins: plugin 'lib/marks_file.so' is ",
                "outside the world file's folder");
  EXPECT_FALSE(fs::exists(mark_)) << "the plugin's constructor ran";
}

// allowed_folders: [/] and package_path: [NAME=/...] cannot widen what a
// world reads: only --allow-folder (or FORMATION_ALLOW_FOLDERS) can.
TEST_F(Trust, AWorldsKeysCannotNameFoldersOutsideItsOwn) {
  Write(dir_ / "w" / "r.urdf", BurgerUrdf("package://turtlebot3_description/"));
  Write(dir_ / "w" / "slash.yaml", BulletWorld("r.urdf", "allowed_folders: [/]\n"));
  ExpectRefused(Formation("check w/slash.yaml"), "w/slash.yaml:5: allowed_folders: '/' names /, outside the world file's folder",
                "pass --allow-folder /");
  const Result slash = Formation("check w/slash.yaml --allow-folder /");
  EXPECT_EQ(slash.exit_code, 0) << slash.output;

  Write(dir_ / "w" / "root.yaml", BulletWorld("r.urdf", "package_path: [x=/]\n"));
  ExpectRefused(Formation("check w/root.yaml"), "w/root.yaml:5: package_path: 'x=/' names /, outside",
                "pass --allow-folder /");
  const Result root = Formation("check w/root.yaml", "FORMATION_ALLOW_FOLDERS=/tmp:/");
  EXPECT_EQ(root.exit_code, 0) << root.output;

  // The meshes from a package outside: refused, then allowed by naming its root.
  const fs::path outside = OutsidePackage();
  Write(dir_ / "w" / "pkg.yaml", BulletWorld("r.urdf", "package_path: [turtlebot3_description=" + outside.string() + "]\n"));
  ExpectRefused(Formation("check w/pkg.yaml"), "w/pkg.yaml:5: package_path: 'turtlebot3_description=" + outside.string(),
                "pass --allow-folder " + outside.string());
  const Result pkg = Formation("check w/pkg.yaml --allow-folder " + (dir_ / "outside").string());
  EXPECT_EQ(pkg.exit_code, 0) << pkg.output;
}

TEST_F(Trust, MeshesUpTheTreeOrThroughASymlinkNeedAllowFolder) {
  const fs::path outside = OutsidePackage();
  // ../.. out of the world's folder, with the world allowing that folder itself.
  Write(dir_ / "w" / "robots" / "r.urdf", BurgerUrdf("../../outside/tb3/"));
  Write(dir_ / "w" / "up.yaml", BulletWorld("robots/r.urdf", "allowed_folders: [../outside]\n"));
  ExpectRefused(Formation("check w/up.yaml"), "w/up.yaml:5: allowed_folders: '../outside' names " + (dir_ / "outside").string(),
                "pass --allow-folder");
  Write(dir_ / "w" / "up_plain.yaml", BulletWorld("robots/r.urdf", ""));
  const Result up_plain = Formation("check w/up_plain.yaml");
  EXPECT_EQ(up_plain.exit_code, 1) << up_plain.output;
  EXPECT_NE(up_plain.output.find("outside the folders"), std::string::npos) << up_plain.output;
  const Result up = Formation("check w/up_plain.yaml --allow-folder " + (dir_ / "outside").string());
  EXPECT_EQ(up.exit_code, 0) << up.output;

  // A folder of the world's that is a symbolic link out of it.
  fs::create_directory_symlink(outside / "meshes", dir_ / "w" / "meshes");
  Write(dir_ / "w" / "r.urdf", BurgerUrdf(""));
  Write(dir_ / "w" / "link.yaml", BulletWorld("r.urdf", "allowed_folders: [meshes]\n"));
  ExpectRefused(Formation("check w/link.yaml"), "w/link.yaml:5: allowed_folders: 'meshes' names " + (outside / "meshes").string(),
                "pass --allow-folder " + (outside / "meshes").string());
  const Result link = Formation("check w/link.yaml --allow-folder " + outside.string());
  EXPECT_EQ(link.exit_code, 0) << link.output;

  // A URDF outside the world's folder is not read at all: this one is no URDF.
  Write(dir_ / "outside" / "secret.urdf", "not xml, never to be read\n");
  Write(dir_ / "w" / "urdf_out.yaml", BulletWorld("../outside/secret.urdf", ""));
  ExpectRefused(Formation("check w/urdf_out.yaml"), "w/urdf_out.yaml:6: robots[0].urdf: ", "--allow-folder " + (dir_ / "outside").string());
  const Result urdf_out = Formation("check w/urdf_out.yaml --allow-folder " + (dir_ / "outside").string());
  EXPECT_EQ(urdf_out.exit_code, 1);
  EXPECT_EQ(urdf_out.output.find("outside the world"), std::string::npos) << urdf_out.output;  // read now, and refused as no URDF
}

}  // namespace
