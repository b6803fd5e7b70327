add_library(formation_engine
  src/kinematic_engine.cc
  src/relative_sensor.cc
  src/trajectory.cc)
add_library(formation::engine ALIAS formation_engine)
target_include_directories(formation_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(formation_engine PUBLIC formation::core)

# formation_engine_bullet: the Bullet backend (btMultiBody robots from URDF).
# Debian ships Bullet twice; this uses the double-precision build (the
# -float64 libraries), so everything that includes Bullet headers must see
# BT_USE_DOUBLE_PRECISION: formation::bullet_sdk carries it. The engine's
# public header includes no Bullet header, so its users need no define.
find_path(FORMATION_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
find_library(FORMATION_BULLET_DYNAMICS_LIB BulletDynamics-float64 REQUIRED)
find_library(FORMATION_BULLET_COLLISION_LIB BulletCollision-float64 REQUIRED)
find_library(FORMATION_BULLET_LINEARMATH_LIB LinearMath-float64 REQUIRED)
add_library(formation_bullet_sdk INTERFACE)
add_library(formation::bullet_sdk ALIAS formation_bullet_sdk)
target_include_directories(formation_bullet_sdk SYSTEM INTERFACE ${FORMATION_BULLET_INCLUDE_DIR})
target_compile_definitions(formation_bullet_sdk INTERFACE BT_USE_DOUBLE_PRECISION)
target_link_libraries(formation_bullet_sdk INTERFACE
  ${FORMATION_BULLET_DYNAMICS_LIB} ${FORMATION_BULLET_COLLISION_LIB} ${FORMATION_BULLET_LINEARMATH_LIB})

# One world's step on several threads (BulletWorldSpec::threads): a TBB arena.
find_package(TBB REQUIRED)
add_library(formation_engine_bullet
  src/bullet_engine.cc
  src/internal/bullet_robot.cc
  src/internal/contact_solver.cc
  src/internal/coulomb.cc
  src/internal/mass_matrix.cc
  src/internal/threaded_world.cc
  src/internal/workers.cc)
add_library(formation::engine_bullet ALIAS formation_engine_bullet)
target_include_directories(formation_engine_bullet
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(formation_engine_bullet
  PUBLIC formation::engine formation::robots
  PRIVATE formation::bullet_sdk TBB::tbb)
