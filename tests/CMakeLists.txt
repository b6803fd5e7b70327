include(GoogleTest)

# One test program per module; each file tests the source file of the same name.
function(formation_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    FORMATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FORMATION_CLI="$<TARGET_FILE:formation>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

formation_test(controllers_test
  SOURCES controllers/formation_model_test.cc controllers/first_order_law_test.cc
          controllers/second_order_law_test.cc controllers/switching_test.cc controllers/desai_law_test.cc
  LIBS formation::controllers)

formation_test(engine_test
  SOURCES engine/kinematic_engine_test.cc engine/relative_sensor_test.cc engine/trajectory_test.cc
  LIBS formation::engine formation::controllers)

formation_test(worlds_test
  SOURCES worlds/world_file_test.cc worlds/simulation_test.cc worlds/paper_worlds_test.cc
  LIBS formation::worlds)

formation_test(cli_test
  SOURCES cli/formation_cli_test.cc
  LIBS formation::worlds)
add_dependencies(cli_test formation)
