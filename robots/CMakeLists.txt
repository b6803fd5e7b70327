add_library(formation_robots src/presets.cc)
add_library(formation::robots ALIAS formation_robots)
target_include_directories(formation_robots PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
