add_executable(formation formation_main.cc sweep_command.cc)
target_link_libraries(formation PRIVATE formation::worlds formation::worlds_bullet formation::sweeps CLI11::CLI11)
