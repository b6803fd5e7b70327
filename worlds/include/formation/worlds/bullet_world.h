// `engine: bullet` for world files: assembles a BulletEngine from a world
// (robots from their URDFs, ground, patches, bumps, solid obstacles) and
// exposes its wheel slip as engine channels (log columns R.wheelK.slip_ratio
// and R.wheelK.lateral_slip, with their statistics in the summary).
// A separate library (formation_worlds_bullet), so that only programs that
// want contact physics link Bullet.
#pragma once

#include <memory>

#include "formation/engine/engine.h"
#include "formation/worlds/world_spec.h"

namespace formation {

// Registers "bullet" with MakeEngine (formation/worlds/engines.h).
void RegisterBulletEngine();

// The engine for a world with `engine: bullet`. Throws WorldError (bad
// world: a robot without urdf, an obstacle that does not move straight) or
// RobotError (a URDF that does not load).
std::unique_ptr<Engine> MakeBulletWorldEngine(const WorldSpec& world);

}  // namespace formation
