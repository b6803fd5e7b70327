find_package(muparser REQUIRED)
add_library(formation_worlds
  src/input.cc
  src/reproduction.cc
  src/robot_files.cc
  src/run.cc
  src/run_outputs.cc
  src/scenes.cc
  src/simulation.cc
  src/world_file.cc
  src/world_spec.cc
  src/yaml_reader.cc)
add_library(formation::worlds ALIAS formation_worlds)
target_include_directories(formation_worlds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(formation_worlds
  PUBLIC formation::engine formation::controllers nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp muparser::muparser)
target_link_libraries(formation_worlds PUBLIC formation::robots)

# engine: bullet for world files; links Bullet (through formation::engine_bullet).
add_library(formation_worlds_bullet src/bullet_world.cc)
add_library(formation::worlds_bullet ALIAS formation_worlds_bullet)
target_link_libraries(formation_worlds_bullet PUBLIC formation::worlds PRIVATE formation::engine_bullet)
