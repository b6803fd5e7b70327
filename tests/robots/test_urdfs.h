// Tiny robot descriptions for the robots and engine tests, built as strings.
#pragma once

#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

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

// A closed cylinder of `segments` sides about the y axis (a wheel in its
// link frame), centred on the origin, as ASCII STL.
inline std::string CylinderStl(double radius, double length, int segments = 24) {
  std::string out = "solid cyl\n";
  auto v = [](double x, double y, double z) {
    return "vertex " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
  };
  auto facet = [&](const std::string& a, const std::string& b, const std::string& c) {
    out += "facet normal 0 0 0\nouter loop\n" + a + b + c + "endloop\nendfacet\n";
  };
  const double h = length / 2;
  for (int k = 0; k < segments; ++k) {
    const double a0 = 2 * std::numbers::pi * k / segments, a1 = 2 * std::numbers::pi * (k + 1) / segments;
    const double x0 = radius * std::cos(a0), z0 = radius * std::sin(a0);
    const double x1 = radius * std::cos(a1), z1 = radius * std::sin(a1);
    facet(v(x0, -h, z0), v(x1, -h, z1), v(x1, h, z1));
    facet(v(x0, -h, z0), v(x1, h, z1), v(x0, h, z0));
    facet(v(0, h, 0), v(x0, h, z0), v(x1, h, z1));
    facet(v(0, -h, 0), v(x1, -h, z1), v(x0, -h, z0));
  }
  return out + "endsolid cyl\n";
}

// A box of full extents (x, y, z) centred on the origin, as ASCII STL.
inline std::string BoxStl(double x, double y, double z) {
  const double c[8][3] = {{-x / 2, -y / 2, -z / 2}, {x / 2, -y / 2, -z / 2}, {x / 2, y / 2, -z / 2},
                          {-x / 2, y / 2, -z / 2},  {-x / 2, -y / 2, z / 2}, {x / 2, -y / 2, z / 2},
                          {x / 2, y / 2, z / 2},    {-x / 2, y / 2, z / 2}};
  const int f[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                        {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::string out = "solid box\n";
  for (const auto& t : f) {
    out += "facet normal 0 0 0\nouter loop\n";
    for (int k : t)
      out += "vertex " + std::to_string(c[k][0]) + " " + std::to_string(c[k][1]) + " " + std::to_string(c[k][2]) + "\n";
    out += "endloop\nendfacet\n";
  }
  return out + "endsolid box\n";
}

// The same box in Collada, in metres.
inline std::string BoxDae(double x, double y, double z) {
  std::string pos;
  for (int k = 0; k < 8; ++k)
    pos += std::to_string((k & 1) ? x / 2 : -x / 2) + " " + std::to_string((k & 2) ? y / 2 : -y / 2) + " " +
           std::to_string((k & 4) ? z / 2 : -z / 2) + " ";
  const std::string faces = "0 2 1 1 2 3 4 5 6 5 7 6 0 1 4 1 5 4 2 6 3 3 6 7 0 4 2 2 4 6 1 3 5 3 7 5";
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box" name="box">
      <mesh>
        <source id="box-pos">
          <float_array id="box-pos-array" count="24">)" + pos + R"(</float_array>
          <technique_common>
            <accessor source="#box-pos-array" count="8" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
        <triangles count="12"><input semantic="VERTEX" source="#box-vtx" offset="0"/><p>)" + faces + R"(</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="n" name="n"><instance_geometry url="#box"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

// A sphere of 2 n^2 triangles (n latitude by n longitude bands), binary
// STL, written to `path`: a large mesh without storing it as text.
inline void WriteSphereStl(const std::string& path, int n, double radius) {
  std::ofstream out(path, std::ios::binary);
  const std::string header(80, '\0');
  out.write(header.data(), 80);
  const std::uint32_t count = 2u * static_cast<std::uint32_t>(n) * static_cast<std::uint32_t>(n);
  out.write(reinterpret_cast<const char*>(&count), 4);
  auto point = [&](int i, int j, float* p) {
    const double th = std::numbers::pi * i / n, ph = 2 * std::numbers::pi * j / n;
    p[0] = static_cast<float>(radius * std::sin(th) * std::cos(ph));
    p[1] = static_cast<float>(radius * std::sin(th) * std::sin(ph));
    p[2] = static_cast<float>(radius * std::cos(th));
  };
  std::vector<char> row;
  for (int i = 0; i < n; ++i) {
    row.clear();
    for (int j = 0; j < n; ++j) {
      float c[4][3];
      point(i, j, c[0]);
      point(i + 1, j, c[1]);
      point(i + 1, j + 1, c[2]);
      point(i, j + 1, c[3]);
      const int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
      for (const auto& t : tris) {
        float facet[12] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) std::memcpy(facet + 3 + 3 * k, c[t[k]], sizeof(float) * 3);
        const char* bytes = reinterpret_cast<const char*>(facet);
        row.insert(row.end(), bytes, bytes + sizeof facet);
        row.push_back(0);
        row.push_back(0);
      }
    }
    out.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
}

}  // namespace formation::testing
