# The formation models and laws: Eigen and the core vocabulary types only.
# Position-independent, so that a law built as a plugin (a shared library,
# examples/custom_law) can link the models it uses.
add_library(formation_controllers
  src/controller.cc
  src/desai_law.cc
  src/distance_gradient_law.cc
  src/first_order_law.cc
  src/formation_model.cc
  src/law_registry.cc
  src/second_order_law.cc
  src/switching.cc)
add_library(formation::controllers ALIAS formation_controllers)
set_target_properties(formation_controllers PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(formation_controllers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(formation_controllers PUBLIC formation::core Eigen3::Eigen)
