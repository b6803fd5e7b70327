# A formation law of one's own, outside the testbed's source tree: a shared
# library that `formation run` loads when a world file names it under
# `plugins:`. Build it against a formation build tree or installed package:
#   cmake -S . -B build -Dformation_DIR=<formation build>/build-tree-package
#   cmake --build build
# Rebuilding it never rebuilds the testbed.
cmake_minimum_required(VERSION 3.22)
project(custom_law LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(formation REQUIRED)

add_library(custom_law MODULE custom_law.cc)  # -> libcustom_law.so
target_link_libraries(custom_law PRIVATE formation::controllers)
target_compile_options(custom_law PRIVATE -Wall -Wextra -Wpedantic)
