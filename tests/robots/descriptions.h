// Robot descriptions laid out as public ROS description packages are, in a
// temporary folder: the project's own small files, each modelled on a kind
// of description users bring (none copied from one).
//   SkidSteerDae:  4-wheel skid steer, its mass on a separate inertial link,
//                  Collada visual meshes, found through a workspace root
//                  (package.xml names the package, its folder differs)
//   SkidSteerStl:  4-wheel skid steer with STL collision meshes (wheel
//                  radius from the mesh), package given as NAME=DIR
//   TwoWheelDae:   2 wheels and two casters, Collada meshes referenced
//                  relative to the URDF (../meshes/...)
//   PioneerLike:   2 wheels without effort limits, a swivel caster (a
//                  caster wheel on a continuous vertical joint), a 3.5 kg
//                  base given 1 kg m^2, visual meshes absent from its package
//   PrimitiveOnly: boxes, cylinders and a ball named neither caster nor wheel
#pragma once

#include <string>
#include <tuple>
#include <utility>

#include "test_urdfs.h"

namespace formation::testing {

struct Description {
  std::string urdf;         // the URDF file
  std::string world_robot;  // keys for the world's robot entry beside `urdf` (indented 4)
  std::string world_top;    // top-level world keys it needs (package_path)
};

inline std::string BoxInertial(double mass, double x, double y, double z, const std::string& xyz = "0 0 0") {
  return "<inertial><origin xyz=\"" + xyz + "\"/><mass value=\"" + std::to_string(mass) + "\"/><inertia ixx=\"" +
         std::to_string(mass * (y * y + z * z) / 12) + "\" iyy=\"" + std::to_string(mass * (x * x + z * z) / 12) +
         "\" izz=\"" + std::to_string(mass * (x * x + y * y) / 12) + "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
}

// A wheel about y: the link's inertia, a cylinder's.
inline std::string WheelInertial(double mass, double radius, double width) {
  const double axial = mass * radius * radius / 2, radial = mass * (3 * radius * radius + width * width) / 12;
  return "<inertial><mass value=\"" + std::to_string(mass) + "\"/><inertia ixx=\"" + std::to_string(radial) +
         "\" iyy=\"" + std::to_string(axial) + "\" izz=\"" + std::to_string(radial) +
         "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
}

inline std::string WheelCollisionCylinder(double radius, double width) {
  return "<collision><origin rpy=\"1.5707963267948966 0 0\"/><geometry><cylinder radius=\"" + std::to_string(radius) +
         "\" length=\"" + std::to_string(width) + "\"/></geometry></collision>";
}

inline std::string Joint(const std::string& name, const std::string& type, const std::string& parent,
                         const std::string& child, const std::string& xyz, const std::string& extra = "") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><origin xyz=\"" + xyz + "\"/>" + extra + "</joint>\n";
}

inline Description SkidSteerDae(const TempDir& dir) {
  const std::string pkg = "ws/src/rover_robot/rover4_description/";
  dir.Write(pkg + "package.xml",
            "<?xml version=\"1.0\"?>\n<package format=\"3\">\n  <name>rover4_description</name>\n"
            "  <version>1.0.0</version>\n</package>\n");
  dir.Write(pkg + "meshes/base.dae", BoxDae(0.8, 0.5, 0.2));
  dir.Write(pkg + "meshes/wheel.dae", BoxDae(0.3, 0.1, 0.3));
  std::string body =
      "<link name=\"base_link\">\n"
      "  <visual><geometry><mesh filename=\"package://rover4_description/meshes/base.dae\"/></geometry></visual>\n"
      "  <collision><origin xyz=\"0 0 0.12\"/><geometry><box size=\"0.8 0.5 0.2\"/></geometry></collision>\n"
      "</link>\n"
      "<link name=\"inertial_link\">" + BoxInertial(20.0, 0.8, 0.5, 0.2, "0 0 0.12") + "</link>\n" +
      Joint("inertial_joint", "fixed", "base_link", "inertial_link", "0 0 0");
  for (const auto& [name, x, y] : {std::tuple{"front_left", 0.25, 0.32}, std::tuple{"rear_left", -0.25, 0.32},
                                   std::tuple{"front_right", 0.25, -0.32}, std::tuple{"rear_right", -0.25, -0.32}}) {
    body += std::string("<link name=\"") + name + "_wheel_link\">" + WheelInertial(2.0, 0.15, 0.1) +
            "<visual><geometry><mesh filename=\"package://rover4_description/meshes/wheel.dae\"/></geometry></visual>" +
            WheelCollisionCylinder(0.15, 0.1) + "</link>\n" +
            Joint(std::string(name) + "_wheel", "continuous", "base_link", std::string(name) + "_wheel_link",
                  std::to_string(x) + " " + std::to_string(y) + " 0",
                  "<axis xyz=\"0 1 0\"/><limit effort=\"40\" velocity=\"20\"/>");
  }
  const std::string urdf =
      dir.Write(pkg + "urdf/rover4.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"rover4\">\n" + body + "</robot>\n");
  return {urdf, "", "package_path: [ws]\n"};
}

inline Description SkidSteerStl(const TempDir& dir) {
  const std::string pkg = "crawler4_description/";
  dir.Write(pkg + "meshes/chassis.stl", BoxStl(0.4, 0.3, 0.1));
  dir.Write(pkg + "meshes/wheel.stl", CylinderStl(0.08, 0.05, 32));
  std::string body =
      "<link name=\"base_link\">" + BoxInertial(8.0, 0.4, 0.3, 0.1, "0 0 0.06") +
      "<visual><origin xyz=\"0 0 0.06\"/><geometry><mesh filename=\"package://crawler4_description/meshes/chassis.stl\"/>"
      "</geometry></visual>"
      "<collision><origin xyz=\"0 0 0.06\"/><geometry><mesh filename=\"package://crawler4_description/meshes/chassis.stl\"/>"
      "</geometry></collision></link>\n";
  for (const auto& [name, x, y] : {std::tuple{"fl", 0.13, 0.2}, std::tuple{"rl", -0.13, 0.2},
                                   std::tuple{"fr", 0.13, -0.2}, std::tuple{"rr", -0.13, -0.2}}) {
    body += std::string("<link name=\"") + name + "_wheel\">" + WheelInertial(0.5, 0.08, 0.05) +
            "<visual><geometry><mesh filename=\"package://crawler4_description/meshes/wheel.stl\"/></geometry></visual>"
            "<collision><geometry><mesh filename=\"package://crawler4_description/meshes/wheel.stl\"/></geometry>"
            "</collision></link>\n" +
            Joint(std::string(name) + "_wheel_joint", "continuous", "base_link", std::string(name) + "_wheel",
                  std::to_string(x) + " " + std::to_string(y) + " 0",
                  "<axis xyz=\"0 1 0\"/><limit effort=\"10\" velocity=\"30\"/>");
  }
  const std::string urdf =
      dir.Write(pkg + "urdf/crawler4.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"crawler4\">\n" + body + "</robot>\n");
  return {urdf, "", "package_path: [crawler4_description=" + (dir.path() / "crawler4_description").string() + "]\n"};
}

inline Description TwoWheelDae(const TempDir& dir) {
  dir.Write("duo/meshes/base.dae", BoxDae(0.3, 0.3, 0.1));
  dir.Write("duo/meshes/wheel.dae", BoxDae(0.07, 0.02, 0.07));
  std::string body =
      "<link name=\"base_footprint\"/>\n"
      "<link name=\"base_link\">" + BoxInertial(2.4, 0.3, 0.3, 0.1, "0 0 0.05") +
      "<visual><origin xyz=\"0 0 0.05\"/><geometry><mesh filename=\"../meshes/base.dae\"/></geometry></visual>"
      "<collision><origin xyz=\"0 0 0.05\"/><geometry><cylinder radius=\"0.15\" length=\"0.08\"/></geometry>"
      "</collision></link>\n" +
      Joint("base_joint", "fixed", "base_footprint", "base_link", "0 0 0.01");
  for (const auto& [name, y] : {std::pair{"left", 0.12}, std::pair{"right", -0.12}}) {
    body += std::string("<link name=\"wheel_") + name + "_link\">" + WheelInertial(0.1, 0.035, 0.02) +
            "<visual><geometry><mesh filename=\"../meshes/wheel.dae\"/></geometry></visual>" +
            WheelCollisionCylinder(0.035, 0.02) + "</link>\n" +
            Joint(std::string("wheel_") + name + "_joint", "continuous", "base_link",
                  std::string("wheel_") + name + "_link", "0 " + std::to_string(y) + " 0.025",
                  "<axis xyz=\"0 1 0\"/><limit effort=\"1.5\" velocity=\"25\"/>");
  }
  for (const auto& [name, x] : {std::pair{"front", 0.11}, std::pair{"back", -0.11}}) {
    body += std::string("<link name=\"caster_") + name + "_link\">" + BoxInertial(0.01, 0.02, 0.02, 0.02) +
            "<collision><geometry><sphere radius=\"0.012\"/></geometry></collision></link>\n" +
            Joint(std::string("caster_") + name + "_joint", "fixed", "base_link", std::string("caster_") + name + "_link",
                  std::to_string(x) + " 0 0.002");
  }
  const std::string urdf = dir.Write("duo/urdf/duo.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"duo\">\n" + body + "</robot>\n");
  return {urdf, "", ""};
}

inline Description PioneerLike(const TempDir& dir) {
  const std::string pkg = "pioneer_like_description/";
  dir.Write(pkg + "package.xml", "<package><name>pioneer_like_description</name></package>\n");
  std::string body =
      "<link name=\"base_link\">\n"
      "  <inertial><origin xyz=\"-0.05 0 0.15\"/><mass value=\"3.5\"/>"
      "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>\n"
      "  <visual><geometry><mesh filename=\"package://pioneer_like_description/meshes/chassis.stl\"/></geometry></visual>\n"
      "  <collision><origin xyz=\"-0.045 0 0.148\"/><geometry><box size=\"0.35 0.25 0.14\"/></geometry></collision>\n"
      "</link>\n";
  for (const auto& [name, y] : {std::pair{"left", 0.158}, std::pair{"right", -0.158}}) {
    body += std::string("<link name=\"") + name + "_hub\">" + WheelInertial(0.5, 0.09, 0.04) +
            "<visual><geometry><mesh filename=\"package://pioneer_like_description/meshes/" + name +
            "_wheel.stl\"/></geometry></visual>" + WheelCollisionCylinder(0.09, 0.04) + "</link>\n" +
            Joint(std::string("base_") + name + "_hub_joint", "continuous", "base_link", std::string(name) + "_hub",
                  "0 " + std::to_string(y) + " 0.09", "<axis xyz=\"0 1 0\"/>");
  }
  body += "<link name=\"swivel\">" + BoxInertial(0.1, 0.05, 0.05, 0.05) + "</link>\n" +
          Joint("base_swivel_joint", "continuous", "base_link", "swivel", "-0.185 0 0.055", "<axis xyz=\"0 0 1\"/>") +
          "<link name=\"center_wheel\">" + WheelInertial(0.1, 0.0375, 0.03) + WheelCollisionCylinder(0.0375, 0.03) +
          "</link>\n" +
          Joint("swivel_wheel_joint", "continuous", "swivel", "center_wheel", "-0.026 0 -0.0175",
                "<axis xyz=\"0 1 0\"/>");
  const std::string urdf =
      dir.Write(pkg + "urdf/pioneer_like.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"pioneer_like\">\n" + body + "</robot>\n");
  return {urdf, "    drive: {wheel_effort: 2.0}\n", ""};
}

inline Description PrimitiveOnly(const TempDir& dir) {
  std::string body =
      "<link name=\"chassis\">" + BoxInertial(2.0, 0.25, 0.2, 0.06, "-0.03 0 0.08") +
      "<visual><origin xyz=\"0 0 0.08\"/><geometry><box size=\"0.25 0.2 0.06\"/></geometry></visual>"
      "<collision><origin xyz=\"0 0 0.08\"/><geometry><box size=\"0.25 0.2 0.06\"/></geometry></collision></link>\n";
  for (const auto& [name, y] : {std::pair{"l", 0.125}, std::pair{"r", -0.125}}) {
    body += std::string("<link name=\"drive_") + name + "\">" + WheelInertial(0.2, 0.05, 0.03) +
            WheelCollisionCylinder(0.05, 0.03) + "</link>\n" +
            Joint(std::string("drive_") + name + "_joint", "continuous", "chassis", std::string("drive_") + name,
                  "0 " + std::to_string(y) + " 0.05", "<axis xyz=\"0 1 0\"/><limit effort=\"0.06\" velocity=\"30\"/>");
  }
  body += "<link name=\"ball\">" + BoxInertial(0.05, 0.03, 0.03, 0.03) +
          "<collision><geometry><sphere radius=\"0.02\"/></geometry></collision></link>\n" +
          Joint("ball_mount", "fixed", "chassis", "ball", "-0.1 0 0.02");
  const std::string urdf = dir.Write("boxbot.urdf", "<?xml version=\"1.0\"?>\n<robot name=\"boxbot\">\n" + body + "</robot>\n");
  return {urdf, "    drive: {casters: [ball]}\n", ""};
}

}  // namespace formation::testing
