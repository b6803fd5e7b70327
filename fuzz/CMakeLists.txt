# libFuzzer targets for the inputs a user hands the testbed: world files,
# sweep files and overrides, URDFs and the run logs `formation render` reads.
# Built with clang when FORMATION_FUZZ is ON (the top-level CMakeLists adds
# -fsanitize=fuzzer-no-link,address,undefined to every module); run them with
# scripts/fuzz.sh [SECONDS].
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "FORMATION_FUZZ needs clang (CXX=clang++); scripts/fuzz.sh configures it")
endif()

function(formation_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

formation_fuzzer(fuzz_world SOURCES fuzz_world.cc LIBS formation::worlds)
formation_fuzzer(fuzz_sweep SOURCES fuzz_sweep.cc LIBS formation::sweeps formation::worlds)
formation_fuzzer(fuzz_urdf SOURCES fuzz_urdf.cc LIBS formation::robots)
# The log reader alone (render/src/run_log.cc), without the renderer's libraries.
formation_fuzzer(fuzz_run_log SOURCES fuzz_run_log.cc ${PROJECT_SOURCE_DIR}/render/src/run_log.cc LIBS formation::worlds)
target_include_directories(fuzz_run_log PRIVATE ${PROJECT_SOURCE_DIR}/render/include)
