include(GoogleTest)

# One test program per module; each file tests the source file of the same name.
# LONG: a gtest filter of tests that may take longer (a time-out of 20 minutes, not 5).
function(formation_test name)
  cmake_parse_arguments(T "" "LONG" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FORMATION_CLI="$<TARGET_FILE:formation>")
  if(T_LONG)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${T_LONG}" TEST_LIST ${name}_short
                         PROPERTIES TIMEOUT 300)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${T_LONG}" TEST_LIST ${name}_long
                         PROPERTIES TIMEOUT 1200)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  endif()
endfunction()

formation_test(controllers_test
  SOURCES controllers/formation_model_test.cc controllers/first_order_law_test.cc
          controllers/second_order_law_test.cc controllers/switching_test.cc controllers/desai_law_test.cc
          controllers/distance_gradient_law_test.cc
  LIBS formation::controllers)

formation_test(engine_test
  SOURCES engine/kinematic_engine_test.cc engine/relative_sensor_test.cc engine/trajectory_test.cc
  LIBS formation::engine formation::controllers)

formation_test(worlds_test
  SOURCES worlds/world_file_test.cc worlds/input_test.cc worlds/simulation_test.cc worlds/paper_worlds_test.cc
          worlds/robot_files_test.cc worlds/run_folder_test.cc worlds/run_outputs_test.cc worlds/output_budget_test.cc worlds/effective_world_test.cc
          worlds/step_study_test.cc worlds/reproduction_test.cc
          controllers/law_registry_test.cc
  LIBS formation::worlds)

# `formation reproduce` runs the paper's study at three steps (REPRODUCTION.md says how long).
formation_test(cli_test
  SOURCES cli/formation_cli_test.cc
  LIBS formation::worlds
  LONG "FormationCli.ReproduceRegeneratesTheCommittedReport")
add_dependencies(cli_test formation)

formation_test(render_test
  SOURCES render/camera_test.cc render/image_test.cc render/log_replay_test.cc render/mesh_loader_test.cc
          render/offscreen_renderer_test.cc render/plots_test.cc render/run_log_test.cc render/video_writer_test.cc
          render/render_command_test.cc render/robot_visuals_test.cc render/mcap_writer_test.cc
          render/mcap_export_test.cc render/robustness_report_test.cc ${PROJECT_SOURCE_DIR}/cli/render_command.cc
          ${PROJECT_SOURCE_DIR}/cli/export_command.cc
  LIBS formation::render formation::worlds CLI11::CLI11)
target_include_directories(render_test PRIVATE ${PROJECT_SOURCE_DIR}/cli)
add_dependencies(render_test formation)  # mcap_export_test runs the program

formation_test(robots_test
  SOURCES robots/robot_model_test.cc robots/urdf_test.cc robots/mesh_test.cc robots/drive_test.cc
          robots/shipped_test.cc robots/presets_test.cc
  LIBS formation::robots)

formation_test(bullet_test
  SOURCES engine/bullet_engine_test.cc engine/bullet_formation_test.cc engine/mass_matrix_test.cc
          engine/contact_solver_test.cc engine/threaded_step_test.cc
  LIBS formation::engine_bullet formation::worlds formation::bullet_sdk)
target_include_directories(bullet_test PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)  # internal/ (mass_matrix_test)

formation_test(sweeps_test
  SOURCES sweeps/world_document_test.cc sweeps/criteria_test.cc sweeps/sweep_file_test.cc
          sweeps/sweep_runner_test.cc sweeps/sweep_results_test.cc sweeps/slurm_test.cc
          sweeps/sweep_command_test.cc sweeps/regions_test.cc
  LIBS formation::sweeps formation::worlds)
add_dependencies(sweeps_test formation)

formation_test(bullet_world_test
  SOURCES worlds/bullet_world_test.cc
  LIBS formation::worlds_bullet)

# A bounded mutation test of the world and sweep parsers through the program:
# 200 mutated files (scripts/mutate_worlds.py), no crash, hang or memory failure.
# No address-space limit under the sanitizers (their shadow memory needs more).
if(FORMATION_SANITIZE)
  set(FORMATION_MUTATE_MEMORY 0)
else()
  set(FORMATION_MUTATE_MEMORY 4096)
endif()
add_test(NAME MutatedInputs.NoCrashHangOrMemoryFailure
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/mutate_worlds.py --count 200 --seed 7 --jobs 1 --timeout 30
                 --memory ${FORMATION_MUTATE_MEMORY} --formation $<TARGET_FILE:formation>)
set_tests_properties(MutatedInputs.NoCrashHangOrMemoryFailure PROPERTIES TIMEOUT 900)

# Law plugins for the loader's tests (worlds/plugins_test.cc): shared
# libraries built beside the tests, as examples/custom_law builds its own.
foreach(plugin good_law old_abi no_register not_a_plugin marks_file)
  add_library(test_plugin_${plugin} MODULE worlds/plugins/${plugin}.cc)
  target_link_libraries(test_plugin_${plugin} PRIVATE formation::controllers)
endforeach()
formation_test(plugins_test
  SOURCES worlds/plugins_test.cc
  LIBS formation::worlds)
foreach(plugin good_law old_abi no_register not_a_plugin)
  string(TOUPPER ${plugin} PLUGIN)
  target_compile_definitions(plugins_test PRIVATE TEST_PLUGIN_${PLUGIN}="$<TARGET_FILE:test_plugin_${plugin}>")
  add_dependencies(plugins_test test_plugin_${plugin})
endforeach()

# What a world file from a stranger cannot make the program do without the
# user's flags: load its plugins, read outside its folder (cli/trust_test.cc).
formation_test(trust_test
  SOURCES cli/trust_test.cc
  LIBS formation::worlds)
target_compile_definitions(trust_test PRIVATE TEST_PLUGIN_MARKS_FILE="$<TARGET_FILE:test_plugin_marks_file>")
add_dependencies(trust_test formation test_plugin_marks_file)

# Under the sanitizers the example is instrumented too (it links the
# instrumented libformation_controllers.a).
if(FORMATION_SANITIZE)
  set(FORMATION_EXAMPLE_FLAGS "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -fno-omit-frame-pointer;-DCMAKE_MODULE_LINKER_FLAGS=-fsanitize=address,undefined")
else()
  set(FORMATION_EXAMPLE_FLAGS "")
endif()
# examples/custom_law as a user builds it: its own CMake project against this
# build tree (find_package(formation)), loaded by `formation run` from its world.
add_test(NAME CustomLawExample.BuildsAgainstTheBuildTreeAndRuns
         COMMAND ${CMAKE_COMMAND}
                 -DEXAMPLE=${PROJECT_SOURCE_DIR}/examples/custom_law
                 -DBINARY=${PROJECT_BINARY_DIR}/examples/custom_law
                 -DPACKAGE=${FORMATION_BUILD_TREE_PACKAGE}
                 -DFORMATION=$<TARGET_FILE:formation>
                 -DOUT=${PROJECT_BINARY_DIR}/examples/custom_law_run
                 "-DTESTBED=$<TARGET_FILE:formation>;$<TARGET_FILE:formation_controllers>"
                 "-DEXTRA=${FORMATION_EXAMPLE_FLAGS}"
                 -P ${PROJECT_SOURCE_DIR}/cmake/TestCustomLaw.cmake)
set_tests_properties(CustomLawExample.BuildsAgainstTheBuildTreeAndRuns PROPERTIES TIMEOUT 600)
# The installed package: installed into a temporary prefix and moved, run and
# rendered with the source and build folders hidden, and built against by a
# project of its own (tests/install/). Alone: ctest -L install.
if(NOT FORMATION_SANITIZE AND NOT FORMATION_FUZZ)
  add_test(NAME Install.RelocatedPackageRunsRendersAndBuilds
           COMMAND ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(Install.RelocatedPackageRunsRendersAndBuilds PROPERTIES
                       LABELS install TIMEOUT 900 ENVIRONMENT "CMAKE_COMMAND=${CMAKE_COMMAND}")
endif()

# The Python module's tests (tests/python/, pytest). Alone: ctest -L python.
if(TARGET formation_python)
  add_test(NAME Python.Pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(Python.Pytest PROPERTIES LABELS python TIMEOUT 600
                       ENVIRONMENT "FORMATION_PYTHON_DIR=${PROJECT_BINARY_DIR}/python;FORMATION_CLI=$<TARGET_FILE:formation>;FORMATION_TEST_PLUGIN=$<TARGET_FILE:test_plugin_marks_file>")
endif()
