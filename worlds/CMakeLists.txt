# Provenance (formation/worlds/build_info.h): the version, git commit, a
# dirty flag and the build type, in a header regenerated at every build but
# rewritten only when it changes, and included by one small file.
set(FORMATION_BUILD_INFO_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(FORMATION_BUILD_TYPE_TEXT "${CMAKE_BUILD_TYPE}")
if(FORMATION_SANITIZE)
  string(APPEND FORMATION_BUILD_TYPE_TEXT "+asan+ubsan")
endif()
add_custom_target(formation_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${FORMATION_BUILD_INFO_DIR}/build_info_generated.h
          -DVERSION=${PROJECT_VERSION} -DBUILD_TYPE=${FORMATION_BUILD_TYPE_TEXT}
          "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
          -P ${PROJECT_SOURCE_DIR}/scripts/cmake/build_info.cmake
  BYPRODUCTS ${FORMATION_BUILD_INFO_DIR}/build_info_generated.h
  COMMENT "" VERBATIM)

find_package(muparser REQUIRED)
add_library(formation_worlds
  src/build_info.cc
  src/effective_world.cc
  src/input.cc
  src/metrics_settings.cc
  src/output_budget.cc
  src/output_file.cc
  src/plugins.cc
  src/reproduction.cc
  src/robot_files.cc
  src/run_folder.cc
  src/run.cc
  src/run_outputs.cc
  src/scenes.cc
  src/simulation.cc
  src/step_study.cc
  src/table_schema.cc
  src/world_file.cc
  src/world_spec.cc
  src/yaml_reader.cc)
add_library(formation::worlds ALIAS formation_worlds)
target_include_directories(formation_worlds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${FORMATION_BUILD_INFO_DIR})
add_dependencies(formation_worlds formation_build_info)
target_link_libraries(formation_worlds
  PUBLIC formation::engine formation::controllers nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp muparser::muparser ${CMAKE_DL_LIBS})
target_link_libraries(formation_worlds PUBLIC formation::robots)

# engine: bullet for world files; links Bullet (through formation::engine_bullet).
add_library(formation_worlds_bullet src/bullet_world.cc)
add_library(formation::worlds_bullet ALIAS formation_worlds_bullet)
target_link_libraries(formation_worlds_bullet PUBLIC formation::worlds PRIVATE formation::engine_bullet)
