# The formation models and laws: Eigen and the core vocabulary types only.
add_library(formation_controllers
  src/controller.cc
  src/desai_law.cc
  src/first_order_law.cc
  src/formation_model.cc
  src/second_order_law.cc
  src/switching.cc)
add_library(formation::controllers ALIAS formation_controllers)
target_include_directories(formation_controllers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(formation_controllers PUBLIC formation::core Eigen3::Eigen)
