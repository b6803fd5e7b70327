add_executable(bench_kinematic kinematic_bench.cc)
target_link_libraries(bench_kinematic PRIVATE formation::worlds benchmark::benchmark)
