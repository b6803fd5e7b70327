# Vocabulary types every module passes around (poses, commands, odometry,
# relative measurements, angle and number helpers). Header-only; it depends
# on nothing of the project, and every other module may use it.
add_library(formation_core INTERFACE)
add_library(formation::core ALIAS formation_core)
target_include_directories(formation_core INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
