// Display models of real robots, built from their mesh files, and the
// three-robot scene the render tests and benchmarks share.
// The robots/ module will load visuals from URDF; until a world names a URDF
// this gives the TurtleBot3 burger its look.
#pragma once

#include <string>
#include <vector>

#include "formation/render/mesh_loader.h"
#include "formation/robots/drive.h"
#include "formation/robots/robot_model.h"
#include "formation/render/scene.h"

namespace formation::render {

// The folder standing in for turtlebot3_description (meshes/bases/..., with
// its LICENSE): $FORMATION_TURTLEBOT3_DIR, then the shipped
// robots/turtlebot3 (ShippedRobotsDir). "" when none has the burger meshes.
std::string FindTurtlebot3Dir();

// The burger's visuals as turtlebot3_burger.urdf places them (base, two
// tyres, the LDS), in the base_footprint frame: origin at the axle centre on
// the ground. The base takes the body's colour; options.max_triangles is the
// budget of the whole robot. Throws RenderError when a
// mesh file is missing.
std::vector<MeshPart> Turtlebot3BurgerVisual(const std::string& turtlebot3_dir,
                                             const MeshLoadOptions& options = {.scale = 0.001, .max_triangles = 8000});

// Three bodies (the given shape) at a leader-follower formation with trails,
// ghosts, sensor wedges, a time stamp and a legend: the scene of the
// rendering benchmark. `t` moves the formation along a circle (radius 1.5).
RenderScene ThreeRobotScene(const BodyShape& shape, double t);

// Any URDF robot's visuals (meshes and primitives with their URDF colours),
// each link at its rest pose, placed in the body frame the engines report:
// x forward, origin at the drive's axle centre on the ground (the lowest
// wheel contact). Meshes above `max_triangles` (the whole robot's budget,
// shared by mesh size) are simplified. Visual meshes must have been loaded
// (UrdfOptions::load_visual_meshes).
std::vector<MeshPart> UrdfVisual(const RobotModel& model, const DriveModel& drive, std::size_t max_triangles = 8000);

}  // namespace formation::render
