// Law plugins: a world's `plugins:` key loads (with the user's leave) a
// shared library whose law then runs like a shipped one; a missing file, a
// library without the entry symbols or of another ABI version is one line
// naming the world file and line. tests/cli/trust_test.cc: the leave itself.
#include "formation/worlds/plugins.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "formation/controllers/law_registry.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {
namespace fs = std::filesystem;

std::string World(const std::string& plugin_entry, const std::string& law = "plugin_hold") {
  return "plugins: [" + plugin_entry + "]\n" + R"(duration: 1
robots:
  - {name: a, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}
  - {name: b, pose: [-0.5, 0, 0], d: 0.05, sensor: {rate: 50}}
formation:
  - follower: b
    leader: a
    desired: {l: 0.5, psi: pi}
    controller: {type: )" + law + ", tag: tagged}\n";
}

// The user's leave to load what the world names (`--allow-plugins`).
const LoadOptions kAllowPlugins{.allow_plugins = true};

std::string ErrorOf(const std::string& text, const LoadOptions& options = kAllowPlugins) {
  try {
    ParseWorld(text, "plugin_world.yaml", options);
  } catch (const WorldError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  return "";
}

TEST(Plugins, APluginsLawRunsAndAppearsInTheSummary) {
  EXPECT_EQ(FindLaw("plugin_hold"), nullptr);  // not shipped: the plugin brings it
  const WorldSpec w = ParseWorld(World(TEST_PLUGIN_GOOD_LAW), "plugin_world.yaml", kAllowPlugins);
  ASSERT_NE(FindLaw("plugin_hold"), nullptr);
  ASSERT_EQ(w.plugins.size(), 1u);
  RunOptions options;
  options.out_dir = (fs::path(::testing::TempDir()) / "plugin_run").string();
  const RunResult r = RunWorld(w, options);
  EXPECT_EQ(r.summary["links"][0]["controller"], "plugin_hold");
  EXPECT_EQ(r.summary["links"][0]["variant"], "tagged");
  // Loading the same file again (a sweep reads its world many times) is no error.
  EXPECT_NO_THROW(ParseWorld(World(TEST_PLUGIN_GOOD_LAW), "plugin_world.yaml", kAllowPlugins));
}

TEST(Plugins, AMissingPluginIsOneLineWithFileLineAndWhatToDo) {
  const std::string m = ErrorOf(World("no_such_law.so"));
  EXPECT_NE(m.find("plugin_world.yaml:1: plugins: plugin 'no_such_law.so' not found"), std::string::npos) << m;
  EXPECT_NE(m.find("FORMATION_PLUGIN_PATH"), std::string::npos) << m;
  // Re-reading a finished run's world (render) does not need it; the law is kept by name.
  const WorldSpec w = ParseWorld(World("no_such_law.so", "law_of_a_plugin"), "plugin_world.yaml",
                                 LoadOptions{.load_plugins = false});
  EXPECT_EQ(w.links[0].controller.type(), "law_of_a_plugin");
}

TEST(Plugins, LibrariesWithoutTheEntrySymbolsOrOfAnotherAbiAreRefused) {
  std::string m = ErrorOf(World(TEST_PLUGIN_NOT_A_PLUGIN));
  EXPECT_NE(m.find("plugin_world.yaml:1: plugins:"), std::string::npos) << m;
  EXPECT_NE(m.find("no formation_law_abi_version()"), std::string::npos) << m;
  m = ErrorOf(World(TEST_PLUGIN_NO_REGISTER));
  EXPECT_NE(m.find("no formation_register_laws"), std::string::npos) << m;
  m = ErrorOf(World(TEST_PLUGIN_OLD_ABI));
  EXPECT_NE(m.find("built for law ABI version 0, this program has " + std::to_string(kLawAbiVersion)),
            std::string::npos)
      << m;
  // A file that is no shared library at all.
  const fs::path text = fs::path(::testing::TempDir()) / "not_a_library.so";
  std::ofstream(text) << "plain text\n";
  m = ErrorOf(World(text.string()));
  EXPECT_NE(m.find("cannot load the plugin"), std::string::npos) << m;
}

TEST(Plugins, EntriesResolveAgainstTheWorldsFolderAndTheSearchPathFirst) {
  const fs::path root = fs::path(::testing::TempDir()) / "plugin_search";
  fs::create_directories(root / "world" / "lib");
  fs::create_directories(root / "override");
  std::ofstream(root / "world" / "lib" / "law.so") << "x";
  std::ofstream(root / "override" / "law.so") << "x";
  unsetenv(kPluginPathVariable);
  EXPECT_EQ(FindPlugin("lib/law.so", (root / "world").string(), nullptr), (root / "world" / "lib" / "law.so").string());
  EXPECT_EQ(FindPlugin("lib/nothing.so", (root / "world").string(), nullptr), "");
  setenv(kPluginPathVariable, ("/nonexistent:" + (root / "override").string()).c_str(), 1);
  EXPECT_EQ(FindPlugin("lib/law.so", (root / "world").string(), nullptr), (root / "override" / "law.so").string());
  unsetenv(kPluginPathVariable);
}

}  // namespace
}  // namespace formation
