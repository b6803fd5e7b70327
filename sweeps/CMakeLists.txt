# formation_sweeps: parameter sweeps over world files (overrides on the world
# document before the strict world parser reads it), pass/fail criteria, a
# resumable parallel runner, results, shard merging and Slurm scripts.
find_package(Threads REQUIRED)
add_library(formation_sweeps
  src/criteria.cc
  src/internal/files.cc
  src/regions.cc
  src/slurm.cc
  src/sweep_file.cc
  src/sweep_results.cc
  src/sweep_runner.cc
  src/world_document.cc)
add_library(formation::sweeps ALIAS formation_sweeps)
target_include_directories(formation_sweeps PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(formation_sweeps
  PUBLIC formation::worlds nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp Threads::Threads)
