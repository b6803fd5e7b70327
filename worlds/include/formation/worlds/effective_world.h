// The world a run actually ran, written as a world file (DIR/world.yaml):
// the spec's document with the spec's seed and duration written in (so
// `--seed`, `--duration` and a sweep's overrides are part of it) and every
// path that was relative to the world file's folder made absolute (robots'
// URDF files, package_path), so that `formation run DIR/world.yaml` repeats
// the run from any working directory.
#pragma once

#include <string>

#include "formation/worlds/world_spec.h"

namespace formation {

// Empty when the spec has no document (built in code). `comment` (one or
// more lines, without '#') heads the text. Throws WorldError when the
// document is not YAML.
std::string EffectiveWorldText(const WorldSpec& world, const std::string& comment);

// The flags `formation run DIR/world.yaml` needs to read what this world
// read, each with a leading space: --allow-folder for its own folder and
// each folder its user allowed, when it reads files of its own (a URDF that
// is no shipped robot, package_path, allowed_folders); --allow-plugins when
// it loads a plugin. A file never grants these itself. "" when none.
std::string RerunFlags(const WorldSpec& world);

// A path as the world resolves it: absolute, or relative to the folder of
// the world file, made absolute against the current directory.
std::string ResolveWorldPath(const WorldSpec& world, const std::string& path);

}  // namespace formation
