// The differential drive of a robot model: which joints are the wheels, on
// which side, their radius, the track, the torque and speed limits, the
// casters and the passive joints. Found from the URDF, every figure
// overridable. Engine-independent (a physics engine turns it into motors).
//
// Detection (when DriveOverrides names no wheels): a wheel is a continuous or
// revolute joint whose axis, at rest and in the root frame, is horizontal and
// lateral (within ~25 degrees of the root y axis), that is mounted rigidly on
// the base (no movable joint between it and the root), and whose joint and
// child link names do not contain "caster". Its radius comes from the child
// link's collision geometry: a cylinder coaxial with the joint, a sphere, or
// a mesh (largest distance of a vertex from the axis). Its side is the sign
// of its centre's y relative to the mean y of all wheels. Several wheels per
// side (skid steer) are allowed. The track is the distance between the mean
// left and mean right wheel centres, measured along the root y axis.
// Casters are links named "caster" and every link beyond a passive joint;
// passive joints are the movable joints that are not wheels.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "formation/robots/robot_model.h"

namespace formation {

struct DriveOverrides {
  // Wheel joint names. Both empty: detected. Otherwise both must be non-empty
  // and name continuous or revolute joints.
  std::vector<std::string> left_wheels;
  std::vector<std::string> right_wheels;
  std::optional<std::vector<std::string>> casters;  // caster link names; unset: detected
  std::optional<double> wheel_radius;       // m, > 0, every wheel
  std::optional<double> track;              // m, > 0
  std::optional<double> wheel_effort;       // N m, > 0, per wheel; replaces the URDF's <limit effort>
  std::optional<double> wheel_speed_limit;  // rad/s, > 0; replaces the URDF's <limit velocity>

  // How messages name these fields: key_prefix + field, e.g.
  // "DriveOverrides::wheel_effort", or "robots[1].drive.wheel_effort" with
  // key_location "world.yaml:12" (where a user sets them) for a world file.
  std::string key_prefix = "DriveOverrides::";
  std::string key_location;
};

enum class WheelSide { kLeft, kRight };

struct WheelInfo {
  int joint = -1;
  int link = -1;  // the joint's child link
  WheelSide side = WheelSide::kLeft;
  double radius = 0.0;                               // m
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // on the axis, root frame, at rest
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();   // joint axis, root frame, unit
  // +1 when a positive joint speed rolls the wheel forward (+x of the root
  // frame), -1 when it rolls it backward.
  double forward_sign = 1.0;
  // Torque limit, N m: the override, else the URDF effort limit, else NaN (unknown).
  double effort = std::numeric_limits<double>::quiet_NaN();
  // Joint speed limit, rad/s: the override, else the URDF velocity limit, else infinity.
  double speed_limit = std::numeric_limits<double>::infinity();
};

struct DriveModel {
  std::vector<WheelInfo> wheels;  // left wheels first, then right, each in joint order
  double track = 0.0;             // m
  double wheel_radius = 0.0;      // m, mean over the wheels
  // Midpoint of the mean left and mean right wheel centres, root frame: the
  // point whose planar pose an engine reports.
  Eigen::Vector3d axle_centre = Eigen::Vector3d::Zero();
  std::vector<int> casters;         // link indices
  std::vector<int> passive_joints;  // movable joints that are not wheels
  int num_wheels(WheelSide side) const;
};

// Throws RobotError naming the model's file: no drivable wheel on a side (the
// message lists each joint considered and why it was rejected), an override
// naming an unknown or non-rotating joint or link, a non-positive override.
// Messages about an override name it as `overrides` says (key_prefix,
// key_location); a missing figure says which override to set.
DriveModel FindDrive(const RobotModel& model, const DriveOverrides& overrides = {});

// What a physics engine needs beyond FindDrive, each failure a RobotError
// naming the link or joint (and the override to set, as FindDrive does):
// every wheel has an effort limit (URDF <limit effort> or wheel_effort) and
// collision geometry; the base (the links fixed to the root) has a mass > 0
// and three positive principal moments; every other body a movable joint
// moves has a mass > 0 and a moment > 0 about that joint's axis.
void CheckPhysicalDrive(const RobotModel& model, const DriveModel& drive, const DriveOverrides& overrides = {});

}  // namespace formation
