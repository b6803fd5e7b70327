# formation_robots: real robots' drive figures (presets), and robots loaded
# from URDF (urdfdom, its XML through tinyxml) with their meshes (assimp;
# large collision meshes simplified with meshoptimizer) and their
# differential drive.
# No physics engine here: the render module uses it for meshes, the engines
# for bodies.
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(meshoptimizer REQUIRED)

add_library(formation_robots
  src/drive.cc
  src/internal/files.cc
  src/mesh.cc
  src/presets.cc
  src/robot_model.cc
  src/shipped.cc
  src/urdf.cc)
add_library(formation::robots ALIAS formation_robots)
target_include_directories(formation_robots PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(formation_robots PRIVATE FORMATION_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(formation_robots
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model assimp::assimp meshoptimizer::meshoptimizer)
