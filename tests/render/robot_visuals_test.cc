#include "formation/render/robot_visuals.h"

#include <gtest/gtest.h>

#include <limits>

#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"

namespace formation::render {
namespace {

TEST(UrdfVisual, PlacesAWafflesVisualsOnTheGroundAroundItsAxle) {
  UrdfOptions load;
  load.load_collision_meshes = false;
  const auto model = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kWafflePi), load);
  const DriveModel drive = FindDrive(*model);
  const std::vector<MeshPart> parts = UrdfVisual(*model, drive, 4000);
  ASSERT_GE(parts.size(), 4u);  // base, two tyres, casters, sensors...
  double z_min = std::numeric_limits<double>::infinity(), y_min = z_min, y_max = -z_min;
  std::size_t triangles = 0;
  for (const MeshPart& p : parts) {
    triangles += p.mesh->triangle_count();
    for (std::size_t i = 0; i < p.mesh->vertex_count(); ++i) {
      const Eigen::Vector3d v = p.origin * Eigen::Vector3d(p.mesh->positions[3 * i], p.mesh->positions[3 * i + 1],
                                                           p.mesh->positions[3 * i + 2]);
      z_min = std::min(z_min, v.z());
      y_min = std::min(y_min, v.y());
      y_max = std::max(y_max, v.y());
    }
  }
  // The tyres touch the ground (z = 0) and the body is centred on the axle:
  // the waffle is about 0.3 m wide, symmetric about y = 0 within a centimetre.
  EXPECT_NEAR(z_min, 0.0, 0.005);
  EXPECT_GT(y_max - y_min, 0.25);
  EXPECT_NEAR(y_max + y_min, 0.0, 0.01);
  EXPECT_LT(triangles, 4000u + 64u * parts.size());  // the budget holds
}

}  // namespace
}  // namespace formation::render
