# A project of its own built against the installed testbed: finds the
# package, links formation::controllers and formation::worlds, and compiles
# every installed public header on its own.
cmake_minimum_required(VERSION 3.22)
project(formation_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(formation 0.1 REQUIRED)

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE formation::controllers formation::worlds)

# Every installed header compiles from the package: one translation unit per
# module folder, including all of its headers.
get_target_property(_include formation::core INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB _modules RELATIVE ${_include}/formation ${_include}/formation/*)
set(_sources "")
foreach(_module IN LISTS _modules)
  file(GLOB_RECURSE _headers RELATIVE ${_include} ${_include}/formation/${_module}/*.h)
  set(_text "")
  foreach(_header IN LISTS _headers)
    string(APPEND _text "#include \"${_header}\"\n")
  endforeach()
  file(WRITE ${CMAKE_BINARY_DIR}/headers/${_module}.cc "${_text}")
  list(APPEND _sources ${CMAKE_BINARY_DIR}/headers/${_module}.cc)
endforeach()
add_library(every_header OBJECT ${_sources})
target_link_libraries(every_header PRIVATE formation::render formation::sweeps formation::worlds_bullet
                                           formation::engine_bullet formation::bullet_sdk)
add_dependencies(consumer every_header)
