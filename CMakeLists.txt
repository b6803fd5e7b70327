cmake_minimum_required(VERSION 3.22)
project(formation_testbed LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FORMATION_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FORMATION_BUILD_TESTS "Build the unit and scenario tests" ON)
option(FORMATION_BUILD_BENCH "Build the benchmarks" ON)
option(FORMATION_FUZZ "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz.sh)" OFF)
option(FORMATION_PYTHON "Build the Python module (when pybind11 is found)" ON)
# Shared, so that the program, the Python module and laws loaded at run time
# share one copy of each library.
option(BUILD_SHARED_LIBS "Build the libraries shared" ON)

# The install layout; the program and the libraries find share/formation
# relative to themselves (cmake/FormationInstall.cmake).
include(GNUInstallDirs)
file(RELATIVE_PATH FORMATION_DATA_FROM_LIBDIR ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_DATADIR}/formation)
file(RELATIVE_PATH FORMATION_DATA_FROM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/formation)
file(RELATIVE_PATH _formation_lib_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN" "$ORIGIN/${_formation_lib_from_bin}")

add_compile_options(-Wall -Wextra -Wpedantic)
if(FORMATION_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FORMATION_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# Layering: core holds the vocabulary types and depends on nothing; controllers
# see Eigen and core only; the engine sees core (what a sensor produces, what a
# command is) but no control law; worlds assemble both; the CLI is the only
# place everything meets.
add_subdirectory(core)
add_subdirectory(controllers)
add_subdirectory(engine)
add_subdirectory(robots)
add_subdirectory(worlds)
add_subdirectory(render)
add_subdirectory(sweeps)
add_subdirectory(cli)
# Not under the sanitizers: the module would need their runtime preloaded into python3.
if(FORMATION_PYTHON AND NOT FORMATION_SANITIZE AND NOT FORMATION_FUZZ)
  # Debian's interpreter, for which python3-pybind11 and python3-numpy are
  # installed (a python3 earlier on PATH, e.g. pyenv's, may lack them).
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "pybind11 not found: no Python module (install pybind11-dev; scripts/setup.sh)")
  endif()
endif()
include(cmake/FormationInstall.cmake)
include(cmake/FormationBuildTree.cmake)

if(FORMATION_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(FORMATION_FUZZ)
  add_subdirectory(fuzz)
endif()
if(FORMATION_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
