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
  src/shipped_data.cc
  src/urdf.cc)
add_library(formation::robots ALIAS formation_robots)
target_include_directories(formation_robots PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The shipped data (share/formation) is found relative to the library or the
# program at run time: only these relative paths are compiled in.
target_compile_definitions(formation_robots PRIVATE
  FORMATION_DATA_FROM_LIBDIR="${FORMATION_DATA_FROM_LIBDIR}"
  FORMATION_DATA_FROM_BINDIR="${FORMATION_DATA_FROM_BINDIR}")
target_link_libraries(formation_robots
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model assimp::assimp meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS})
