# The Python module `formation` (pybind11 from Debian's pybind11-dev): load,
# run and sweep worlds from Python, read logs as NumPy arrays, and laws
# written in Python that the C++ tick calls, given to a run or registered by
# name for world files (docs/python.md).
add_library(formation_python MODULE formation_module.cc python_controller.cc registered_law.cc)
target_link_libraries(formation_python PRIVATE pybind11::module formation::worlds formation::worlds_bullet
                                               formation::sweeps formation::render)
# The controllers' internal helpers (Measure, HoldIfNoFreshSample) for the
# Python law's input, as the shipped laws use them.
target_include_directories(formation_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
pybind11_extension(formation_python)
set_target_properties(formation_python PROPERTIES OUTPUT_NAME formation CXX_VISIBILITY_PRESET hidden
                                                  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)

# Installed beside the libraries (lib/python3/dist-packages on Debian's
# layout), found there through its RPATH.
set(FORMATION_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the Python module, below the prefix")
file(RELATIVE_PATH _formation_lib_from_python ${CMAKE_INSTALL_PREFIX}/${FORMATION_PYTHON_INSTALL_DIR}
     ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(formation_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_formation_lib_from_python}")
install(TARGETS formation_python LIBRARY DESTINATION ${FORMATION_PYTHON_INSTALL_DIR})
