add_executable(bench_kinematic kinematic_bench.cc)
target_link_libraries(bench_kinematic PRIVATE formation::worlds benchmark::benchmark)

# Rendering: frames per second at 1280x720 and the video's share of a run.
add_executable(bench_render render_bench.cc)
target_link_libraries(bench_render PRIVATE formation::render formation::worlds benchmark::benchmark)
target_compile_definitions(bench_render PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Bare OSMesa, linked here only (the renderer loads it at run time), for
# BM_FrameOverBareOsMesa: llvmpipe's own cost for the frame's triangles.
find_path(FORMATION_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_library(FORMATION_BENCH_OSMESA_LIBRARY OSMesa)
if(FORMATION_OSMESA_INCLUDE_DIR AND FORMATION_BENCH_OSMESA_LIBRARY)
  target_include_directories(bench_render PRIVATE ${FORMATION_OSMESA_INCLUDE_DIR})
  target_link_libraries(bench_render PRIVATE ${FORMATION_BENCH_OSMESA_LIBRARY})
  target_compile_definitions(bench_render PRIVATE FORMATION_BENCH_BARE_OSMESA=1)
endif()

# The Bullet engine: throughput at 1..1000 robots, overhead over bare Bullet
# (which needs the engine's internal builder and Bullet itself), accuracy.
add_executable(bench_bullet bullet_bench.cc)
target_include_directories(bench_bullet PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(bench_bullet PRIVATE formation::engine_bullet formation::bullet_sdk benchmark::benchmark)

# Sweeps: runs per minute of the shipped campaign on one and two worker threads (the parallel speed-up).
add_executable(bench_sweep sweep_bench.cc)
target_link_libraries(bench_sweep PRIVATE formation::sweeps benchmark::benchmark)
target_compile_definitions(bench_sweep PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# MuJoCo on the Bullet engine's scene, for comparison: built when MuJoCo
# (Debian's libmujoco-dev) is installed. Its exported target names an include
# folder Debian does not ship (libqhull_r); only the folders that exist are kept.
find_package(mujoco CONFIG QUIET)
if(TARGET mujoco::mujoco)
  get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mujoco_existing "")
  foreach(_dir IN LISTS _mujoco_includes)
    if(EXISTS "${_dir}")
      list(APPEND _mujoco_existing "${_dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_existing}")
  add_executable(bench_mujoco mujoco_bench.cc)
  target_link_libraries(bench_mujoco PRIVATE formation::engine_bullet mujoco::mujoco benchmark::benchmark)
endif()
