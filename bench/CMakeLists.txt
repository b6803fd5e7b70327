add_executable(bench_kinematic kinematic_bench.cc)
target_link_libraries(bench_kinematic PRIVATE formation::worlds benchmark::benchmark)

# Rendering: frames per second at 1280x720 and the video's share of a run.
add_executable(bench_render render_bench.cc)
target_link_libraries(bench_render PRIVATE formation::render formation::worlds benchmark::benchmark)
target_compile_definitions(bench_render PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The Bullet engine: throughput at 1..1000 robots, overhead over bare Bullet
# (which needs the engine's internal builder and Bullet itself), accuracy.
add_executable(bench_bullet bullet_bench.cc)
target_include_directories(bench_bullet PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
target_link_libraries(bench_bullet PRIVATE formation::engine_bullet formation::bullet_sdk benchmark::benchmark)

# Sweeps: runs per minute of the shipped campaign on one and two worker threads (the parallel speed-up).
add_executable(bench_sweep sweep_bench.cc)
target_link_libraries(bench_sweep PRIVATE formation::sweeps benchmark::benchmark)
target_compile_definitions(bench_sweep PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
