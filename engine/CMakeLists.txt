add_library(formation_engine
  src/kinematic_engine.cc
  src/relative_sensor.cc
  src/trajectory.cc)
add_library(formation::engine ALIAS formation_engine)
target_include_directories(formation_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_engine PUBLIC formation::controller_io)
