add_executable(formation formation_main.cc)
target_link_libraries(formation PRIVATE formation::worlds CLI11::CLI11)
