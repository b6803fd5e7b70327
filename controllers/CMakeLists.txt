# What a sensor produces and a controller consumes: plain data, no dependencies.
add_library(formation_controller_io INTERFACE)
add_library(formation::controller_io ALIAS formation_controller_io)
target_include_directories(formation_controller_io INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The formation models and laws: Eigen and the I/O types only.
add_library(formation_controllers
  src/controller.cc
  src/desai_law.cc
  src/first_order_law.cc
  src/formation_model.cc
  src/second_order_law.cc
  src/switching.cc)
add_library(formation::controllers ALIAS formation_controllers)
target_include_directories(formation_controllers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(formation_controllers PUBLIC formation::controller_io Eigen3::Eigen)
