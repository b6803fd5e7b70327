// Engines by the name world files use (`engine:`). The kinematic engine is
// always there; a physics engine registers itself from its own library
// (RegisterBulletEngine in formation/worlds/bullet_world.h), so that what
// does not simulate contact never links the physics library.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "formation/engine/engine.h"
#include "formation/worlds/world_spec.h"

namespace formation {

using EngineFactory = std::function<std::unique_ptr<Engine>(const WorldSpec& world)>;

// Call before any simulation starts (not thread-safe against MakeEngine).
void RegisterEngine(const std::string& name, EngineFactory factory);

// Engines a world file may name: the registered ones, and `bullet` (whose
// keys every program reads, registered or not), as "bullet, kinematic, ...".
bool IsKnownEngine(const std::string& name);
std::string KnownEngines();

// Builds the world's engine; throws WorldError naming the engine and the
// known ones when it is not registered in this program.
std::unique_ptr<Engine> MakeEngine(const WorldSpec& world);

}  // namespace formation
