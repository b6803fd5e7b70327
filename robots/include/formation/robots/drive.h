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
//
// Skid steer. With several wheels a side (or wheels off the axle line) a
// robot turns by dragging its wheels sideways, and turns slower than a
// differential drive with the same rim speeds. The kinematic model of Mandow
// et al. (2007, "Experimental kinematics for wheeled skid-steer mobile
// robots", IEEE/RSJ IROS) places the instantaneous centres of rotation of
// the left and right treads further apart than the wheels: at chi times the
// track, chi >= 1 the ICR expansion factor. Rim speeds v_l, v_r then move the
// robot at v = (v_l + v_r) / 2, w = (v_r - v_l) / (chi track), and a command
// (v, w) needs v_l,r = v -+ w chi track / 2. DriveModel::icr_expansion is
// chi: 1 for a differential drive, else the override or, by default, the
// quasi-static Coulomb estimate below (for the robot's weight on its wheels
// and isotropic friction, where it depends on the layout only).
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
  // Skid steer's ICR expansion factor chi (>= 1), or the effective track
  // chi track (m, >= the track); at most one. Unset: estimated.
  std::optional<double> icr_expansion;
  std::optional<double> effective_track;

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
  // Mandow's chi (above): 1 for wheels on one axle line.
  double icr_expansion = 1.0;
  int num_wheels(WheelSide side) const;
  // Whether the wheels are off one axle line (several a side): a skid steer.
  bool skid_steer() const;
  // chi track, m: what (v, w) and the wheel speeds are converted with.
  double effective_track() const { return icr_expansion * track; }
  // A wheel's rim speed for the command (v, w): v -+ w chi track / 2 (left,
  // right), m/s, positive forward.
  double RimSpeed(const WheelInfo& wheel, double v, double w) const;
};

// Throws RobotError naming the model's file: no drivable wheel on a side (the
// message lists each joint considered and why it was rejected), an override
// naming an unknown or non-rotating joint or link, a non-positive override.
// Messages about an override name it as `overrides` says (key_prefix,
// key_location); a missing figure says which override to set.
DriveModel FindDrive(const RobotModel& model, const DriveOverrides& overrides = {});

// ---- skid steer on Coulomb friction (quasi-static) ---------------------------

// The static load on each wheel (N, in drive.wheels' order) of a robot of
// `weight` (N) with its centre of mass at `com` (root frame, x and y used):
// the least-norm loads whose sum and moments carry the weight there (for
// four wheels in a rectangle, the lever rule on both axes). Wheels only (no
// casters); all equal when the moments cannot be balanced (one axle line).
std::vector<double> StaticWheelLoads(const DriveModel& drive, double weight, const Eigen::Vector3d& com);

// The robot turning in place, slowly, on Coulomb friction (mu along each
// wheel's rolling direction, mu2 across it; the maximal-dissipation force of
// that ellipse), each wheel at its commanded rim speed (motors strong
// enough). Rim speeds +-U turn it at the rate w where the ground's sideways
// pull on the wheels and its yaw moment about the spin centre cancel; chi =
// U / (w track / 2). Loads symmetric left to right (the centre on the x
// axis).
struct SkidSteerSpin {
  double icr_expansion = 1.0;    // chi
  // The spin centre's x from the axle centre, m (root frame): 0 for a
  // symmetric robot, towards the heavier axle otherwise.
  double spin_centre_x = 0.0;
  // The ground's moment about the spin centre with every wheel dragged round
  // it (friction across each wheel's arm): sum_i mu N_i |r_i|, N m. An upper
  // bound on the moment the turn needs.
  double drag_moment = 0.0;
  // What the motors could push with about the centre, friction permitting:
  // sum_i effort_i / r_i |y_i|, N m. At least drag_moment: the motors can
  // turn the robot even against every wheel dragged round (a sufficient
  // condition; `reachable` is the exact one).
  double drive_moment = 0.0;
  // The largest torque a wheel's motor must give in the turn (its share of
  // the sliding friction along its rolling direction, times its radius), N m,
  // and whether every wheel's effort covers its own (an unknown effort does
  // not): then the turn is reachable at any rate the wheels' speed limits
  // allow (Coulomb friction does not depend on the speed).
  double motor_torque = 0.0;
  bool reachable = false;
};
SkidSteerSpin QuasiStaticSpin(const DriveModel& drive, const std::vector<double>& loads, double mu, double mu2);

// chi as FindDrive estimates it: QuasiStaticSpin for the model's weight (its
// links' inertials, at rest) on isotropic friction. 1 when !drive.skid_steer().
double EstimateIcrExpansion(const RobotModel& model, const DriveModel& drive);
// What a physics engine needs beyond FindDrive, each failure a RobotError
// naming the link or joint (and the override to set, as FindDrive does):
// every wheel has an effort limit (URDF <limit effort> or wheel_effort) and
// collision geometry; the base (the links fixed to the root) has a mass > 0
// and three positive principal moments; every other body a movable joint
// moves has a mass > 0 and a moment > 0 about that joint's axis.
void CheckPhysicalDrive(const RobotModel& model, const DriveModel& drive, const DriveOverrides& overrides = {});

}  // namespace formation
