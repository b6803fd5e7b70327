# formation_render: off-screen OpenGL (OSMesa, loaded at run time), PNG
# (libpng), H.264 video (the ffmpeg program), text (FreeType), meshes
# (assimp + meshoptimizer) and the run plots (python3-matplotlib).
# Never links Bullet or engine internals: it draws plain scene descriptions.
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
find_package(assimp REQUIRED)
find_package(meshoptimizer REQUIRED)
find_path(FORMATION_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_path(FORMATION_GLEXT_INCLUDE_DIR GL/glext.h)
if(NOT FORMATION_OSMESA_INCLUDE_DIR OR NOT FORMATION_GLEXT_INCLUDE_DIR)
  message(FATAL_ERROR "render/: GL/osmesa.h or GL/glext.h not found: install libosmesa6-dev and libgl-dev (scripts/setup.sh)")
endif()

add_library(formation_render
  src/camera.cc
  src/image.cc
  src/log_replay.cc
  src/mesh_loader.cc
  src/offscreen_renderer.cc
  src/plots.cc
  src/robot_visuals.cc
  src/run_log.cc
  src/scene.cc
  src/video_writer.cc
  src/internal/gl_api.cc
  src/internal/process.cc
  src/internal/text.cc)
add_library(formation::render ALIAS formation_render)
target_include_directories(formation_render
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${FORMATION_OSMESA_INCLUDE_DIR})
target_link_libraries(formation_render
  PUBLIC formation::worlds Eigen3::Eigen
  PRIVATE PNG::PNG Freetype::Freetype assimp::assimp meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS})
