// Reading world files (YAML). Strict: an unknown key, a wrong type or a
// missing field is an error naming the file, the line and the key.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "formation/worlds/world_spec.h"

namespace formation {

// A user-facing error: the message says where and what ("file:line: key: ..."),
// on one line: control characters a file put into it (a name or value with a
// newline, say) are written as escapes (\n, \xHH).
class WorldError : public std::runtime_error {
 public:
  explicit WorldError(const std::string& what) : std::runtime_error(OneLine(what)) {}

  static std::string OneLine(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (const char ch : text) {
      const auto c = static_cast<unsigned char>(ch);
      if (c == '\n') {
        out += "\\n";
      } else if (c == '\r') {
        out += "\\r";
      } else if ((c < 0x20 && c != '\t') || c == 0x7f) {
        static const char* kHex = "0123456789abcdef";
        out += "\\x";
        out.push_back(kHex[c >> 4]);
        out.push_back(kHex[c & 15]);
      } else {
        out.push_back(ch);
      }
    }
    return out;
  }
};

// A run of more than this many engine steps (2.8 h at 1 ms) is "large":
// legal, but it needs LoadOptions::allow_large (`--allow-large`).
inline constexpr std::int64_t kLargeRunSteps = 10'000'000;

// Folders, ':'-separated, that the user allows every world's files to be
// read from, as LoadOptions::allow_folders (`--allow-folder`) does.
inline constexpr const char* kAllowFoldersVariable = "FORMATION_ALLOW_FOLDERS";

// The smallest sensor offset d (m) a follower may have, and the smallest
// non-zero d of any robot: its law divides by d (w = u_y / d), and below a
// micrometre a 1 m/s lateral command asks for more than 1e6 rad/s.
inline constexpr double kMinOffset = 1e-6;

struct LoadOptions {
  bool allow_large = false;  // accept a run of more than kLargeRunSteps steps
  // Load the shared libraries `plugins:` names (their laws register). Off
  // (re-rendering a finished run, whose world.yaml copy sits elsewhere): a
  // law type no loaded library registers is kept by name, its keys unread,
  // and it cannot be simulated.
  bool load_plugins = true;
  // The user's leave to load the libraries `plugins:` names
  // (`--allow-plugins`). Without it only a library found in a folder of
  // FORMATION_PLUGIN_PATH is loaded; any other is an error naming the flag.
  bool allow_plugins = false;
  // Find and check the plugins (found, allowed), load none; their laws are
  // kept by name (`formation sweep --dry-run`).
  bool check_plugins_only = false;
  // Folders beyond the world file's own that its URDFs and meshes may be
  // read from (`--allow-folder`; FORMATION_ALLOW_FOLDERS adds more). The
  // world's `allowed_folders` and `package_path` may name folders inside
  // these or inside its own folder only.
  std::vector<std::string> allow_folders = {};
  // Refuse `allowed_folders` / `package_path` entries outside those folders.
  // Off (drawing a finished run): they are kept, and still nothing outside
  // the folders is read.
  bool confine_keys = true;
};

// The folders a file at `source_name` may read from, symbolic links
// resolved: its own folder first, then LoadOptions::allow_folders and
// FORMATION_ALLOW_FOLDERS (a world's WorldSpec::read_roots).
std::vector<std::string> ReadFoldersOf(const std::string& source_name, const LoadOptions& options);
// Whether `path`, its symbolic links resolved, is one of `folders` (their
// links resolved too) or lies below one.
bool InsideReadFolders(const std::string& path, const std::vector<std::string>& folders);

// Reads the file (a regular file of at most kMaxInputFileBytes, input.h)
// and parses it. Every numeric key is checked against its documented range
// (docs/world-files.md), every integer parsed as an integer.
WorldSpec LoadWorldFile(const std::string& path, const LoadOptions& options = {});
WorldSpec ParseWorld(const std::string& yaml_text, const std::string& source_name,
                     const LoadOptions& options = {});

// duration / time_step, rounded: the run's engine steps (0 for a bad spec,
// never an overflow).
std::int64_t RunSteps(const WorldSpec& world);
// The work of a run, for messages: "30000 engine steps (30 s at 0.001 s) x 3 bodies = 90000 body-steps".
std::string WorkText(const WorldSpec& world);
// Replaces the duration (`formation run --duration`), checked as the world
// file's: its range, above every sensor latency, and the large-run limit.
void SetDuration(WorldSpec& world, double duration, const LoadOptions& options);

// Checks cross-references (leaders exist, no cycles, followers carry a
// sensor, ...) and values; throws WorldError. LoadWorldFile calls it.
void ValidateWorld(const WorldSpec& world);

}  // namespace formation
