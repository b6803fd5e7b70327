// Tiny robot descriptions for the robots and engine tests, built as strings.
#pragma once

#include <stdlib.h>  // mkdtemp

#include <filesystem>
#include <fstream>
#include <string>

namespace formation::testing {

inline std::string Inertial(double mass, double i = 1e-3, double com_x = 0.0) {
  return "<inertial><origin xyz=\"" + std::to_string(com_x) + " 0 0\"/><mass value=\"" + std::to_string(mass) +
         "\"/><inertia ixx=\"" + std::to_string(i) +
         "\" iyy=\"" + std::to_string(i) + "\" izz=\"" + std::to_string(i) +
         "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
}

// A continuous wheel joint at (x, y, radius) with a cylinder of `radius`
// coaxial with its axis (axis_y = +1 or -1: the URDF axis "0 axis_y 0").
inline std::string Wheel(const std::string& name, double x, double y, double radius, int axis_y = 1,
                         const std::string& limit = "<limit effort=\"2\" velocity=\"20\"/>") {
  return "<link name=\"" + name + "_link\">" + Inertial(0.05, 2e-5) +
         "<collision><origin rpy=\"1.5707963267948966 0 0\"/><geometry><cylinder radius=\"" + std::to_string(radius) +
         "\" length=\"0.02\"/></geometry></collision></link>"
         "<joint name=\"" + name + "_joint\" type=\"continuous\"><parent link=\"base\"/><child link=\"" + name +
         "_link\"/><origin xyz=\"" + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(radius) +
         "\"/><axis xyz=\"0 " + std::to_string(axis_y) + " 0\"/>" + limit + "</joint>";
}

// A ball caster welded to the base at (x, 0), touching the ground.
inline std::string BallCaster(double x, double radius = 0.01) {
  return "<link name=\"caster_link\">" + Inertial(0.01, 1e-6) +
         "<collision><geometry><sphere radius=\"" + std::to_string(radius) + "\"/></geometry></collision></link>"
         "<joint name=\"caster_joint\" type=\"fixed\"><parent link=\"base\"/><child link=\"caster_link\"/>"
         "<origin xyz=\"" + std::to_string(x) + " 0 " + std::to_string(radius) + "\"/></joint>";
}

// The base: 1 kg with its centre of mass 3 cm behind the origin (the axle of
// the robots below), so a robot with a caster behind rests on it.
inline std::string Robot(const std::string& name, const std::string& body, double base_mass = 1.0) {
  return "<?xml version=\"1.0\"?>\n<robot name=\"" + name + "\">\n<link name=\"base\">" +
         Inertial(base_mass, 0.01, -0.03) +
         "<collision><origin xyz=\"0 0 0.06\"/><geometry><box size=\"0.2 0.15 0.04\"/></geometry></collision>"
         "</link>\n" + body + "\n</robot>\n";
}

// A differential drive: wheels of radius 0.04 m at y = +-0.1 m (the right
// one with axis -y), a ball caster behind.
inline std::string DiffDriveUrdf() {
  return Robot("diff", Wheel("left", 0, 0.1, 0.04, 1) + "\n" + Wheel("right", 0, -0.1, 0.04, -1) + "\n" +
                           BallCaster(-0.08, 0.01));
}

// Skid steer: two wheels per side.
inline std::string SkidSteerUrdf() {
  return Robot("skid", Wheel("front_left", 0.08, 0.12, 0.04) + Wheel("rear_left", -0.08, 0.12, 0.04) +
                           Wheel("front_right", 0.08, -0.12, 0.04) + Wheel("rear_right", -0.08, -0.12, 0.04));
}

// A fresh temporary folder, removed when the object goes.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "formation_test_XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temporary folder");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::string Write(const std::string& relative, const std::string& text) const {
    const std::filesystem::path p = path_ / relative;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

 private:
  std::filesystem::path path_;
};

// One triangle-fan square (two triangles) in ASCII STL, in the z = 0 plane,
// from (0, 0) to (size, size).
inline std::string SquareStl(double size = 1.0) {
  const std::string s = std::to_string(size);
  return "solid sq\n"
         "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " + s + " 0 0\nvertex " + s + " " + s +
         " 0\nendloop\nendfacet\n"
         "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex " + s + " " + s + " 0\nvertex 0 " + s +
         " 0\nendloop\nendfacet\n"
         "endsolid sq\n";
}

// A unit cube (corners 0 and 1) as Wavefront OBJ.
inline std::string CubeObj() {
  return "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
         "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
}

// One triangle (0,0,0) (2,0,0) (0,2,0) in Collada, in centimetres (<unit meter="0.01">).
inline std::string TriangleDae() {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri">
      <mesh>
        <source id="tri-pos">
          <float_array id="tri-pos-array" count="9">0 0 0 2 0 0 0 2 0</float_array>
          <technique_common>
            <accessor source="#tri-pos-array" count="3" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="n" name="n"><instance_geometry url="#tri"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

}  // namespace formation::testing
