add_executable(formation formation_main.cc export_command.cc render_command.cc sweep_command.cc)
target_link_libraries(formation PRIVATE formation::worlds formation::worlds_bullet formation::sweeps formation::render CLI11::CLI11)
