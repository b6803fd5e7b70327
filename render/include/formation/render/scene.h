// What the renderer draws: a plain description of one instant, built by the
// caller (the log replay, a test, a benchmark) and independent of any engine.
// Units are the world's (metres in metric worlds); z is up, the ground is z = 0.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "formation/core/types.h"  // Pose2

namespace formation::render {

// Linear RGB in [0, 1] and opacity (1: opaque).
struct Colour {
  float r = 0.0f, g = 0.0f, b = 0.0f, a = 1.0f;
};

struct Point2 {
  double x = 0.0, y = 0.0;
};

// A triangle mesh in its own frame. Vertices are not shared across sharp
// edges, so normals are per corner where the surface creases.
struct TriangleMesh {
  std::vector<float> positions;        // x, y, z per vertex
  std::vector<float> normals;          // unit normal per vertex, same length as positions
  std::vector<float> colours;          // r, g, b per vertex; empty: the part's colour
  std::vector<std::uint32_t> indices;  // three per triangle
  std::size_t vertex_count() const { return positions.size() / 3; }
  std::size_t triangle_count() const { return indices.size() / 3; }
};

// One mesh placed in a body's frame (x forward, y left, z up, origin at the
// axle centre on the ground), e.g. a URDF link's visual.
struct MeshPart {
  std::shared_ptr<const TriangleMesh> mesh;   // shared: the renderer keeps one GPU copy per mesh
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Colour colour{0.5f, 0.5f, 0.5f, 1.0f};     // when the mesh has no vertex colours
  bool use_body_colour = false;               // draw this part in the body's colour instead
};

// A robot drawn as a disc of the body's colour with a light heading wedge.
struct SimpleShape {
  double radius = 0.1;
  double height = 0.0;  // 0: half the radius
};
struct MeshShape {
  std::vector<MeshPart> parts;
};
using BodyShape = std::variant<SimpleShape, MeshShape>;

struct Body {
  std::string name;
  Pose2 pose;  // axle centre and heading
  Colour colour;
  BodyShape shape = SimpleShape{};
  // Distance d of the reference point C ahead of the axle; > 0 marks C with a dot.
  double reference_offset = 0.0;
};

struct Obstacle {
  enum class Kind { kCylinder, kBox };
  Kind kind = Kind::kCylinder;
  Pose2 pose;
  double radius = 0.1;              // kCylinder
  double size_x = 0.2, size_y = 0.2;  // kBox, full extents
  double height = 0.2;
  Colour colour{0.45f, 0.42f, 0.40f, 1.0f};
};

// A rectangle of the ground with its own surface (e.g. a low-friction patch).
struct GroundPatch {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;
  Colour colour{0.55f, 0.70f, 0.85f, 1.0f};
};

// The path a body has taken, oldest point first. The renderer uploads only
// the points appended since the previous frame when the older ones are unchanged.
struct Trail {
  std::string body;  // identifies the trail across frames
  Colour colour;
  std::vector<Point2> points;
  float width_px = 2.5f;
};

// Where a follower's reference point should be (the desired formation).
struct Ghost {
  std::string body;
  Colour colour;
  Point2 position;
  double radius = 0.05;
};

// A relative sensor's footprint: range and field of view from its apex. A
// wedge is filled; a full circle is drawn as its rim with a band inside it.
struct SensorWedge {
  std::string body;
  Colour colour;
  Pose2 apex;
  double range = 1.0;          // infinite: not drawn
  double fov = 2.0 * std::numbers::pi;  // full opening angle, centred on apex.theta
};

struct LegendEntry {
  enum class Symbol { kBody, kGhost, kTrail, kSensor, kPatch };
  Symbol symbol = Symbol::kBody;
  Colour colour;
  std::string label;
};

struct Ground {
  Colour colour{0.94f, 0.94f, 0.92f, 1.0f};
  Colour grid_colour{0.78f, 0.78f, 0.76f, 1.0f};
  bool grid = true;
  double grid_spacing = 0.0;  // 0: a round number giving about ten lines across the view
};

struct RenderScene {
  Ground ground;
  std::vector<GroundPatch> patches;
  std::vector<Body> bodies;
  std::vector<Obstacle> obstacles;
  std::vector<Trail> trails;
  std::vector<Ghost> ghosts;
  std::vector<SensorWedge> sensors;
  double time = std::numeric_limits<double>::quiet_NaN();  // simulated time, s; NaN: no time stamp
  std::string title;                                        // top left, above the time stamp
  std::vector<LegendEntry> legend;                          // top right
  bool scale_bar = true;                                    // top-down views only
  std::string length_unit = "m";                            // the scale bar's unit
};

// A robot keeps its body (role) colour in every view whatever its mesh
// says. RoleTint: how much to tint a mesh robot's own colours towards its
// body colour, kRoleTint when its parts in the body colour cover less than a
// quarter of its surface (a URDF that colours every link, or all but its
// wheels), else 0. TintParts: the parts with their colours (vertex colours
// too, in copies of the meshes) mixed towards `body` by `amount`.
inline constexpr float kRoleTint = 0.6f;
float RoleTint(const std::vector<MeshPart>& parts);
std::vector<MeshPart> TintParts(const std::vector<MeshPart>& parts, const Colour& body, float amount);

// The colours the replay gives robots in order (a qualitative palette that
// stays distinct on the light ground).
Colour PaletteColour(int index);

}  // namespace formation::render
