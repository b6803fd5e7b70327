# `cmake --install build [--prefix DIR]`: the program, the libraries and their
# public headers, the CMake package (find_package(formation), targets
# formation::<module>), and the shipped robots, worlds and plot scripts in
# share/formation. The build tree gets the same share/formation as links to
# the source folders, so built and installed programs find their data the
# same way.
include(CMakePackageConfigHelpers)

set(FORMATION_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/formation)
set(FORMATION_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/formation)

# The build tree's share/formation.
set(_formation_build_data ${PROJECT_BINARY_DIR}/share/formation)
file(MAKE_DIRECTORY ${_formation_build_data})
foreach(_pair "robots=robots" "worlds=worlds" "plots=render/plots")
  string(REPLACE "=" ";" _pair "${_pair}")
  list(GET _pair 0 _name)
  list(GET _pair 1 _source)
  if(NOT EXISTS ${_formation_build_data}/${_name})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${_source} ${_formation_build_data}/${_name} SYMBOLIC)
  endif()
endforeach()

set(_formation_modules core controllers engine engine_bullet bullet_sdk robots worlds worlds_bullet render sweeps)
set(_formation_targets "")
foreach(_module IN LISTS _formation_modules)
  set_target_properties(formation_${_module} PROPERTIES EXPORT_NAME ${_module})
  list(APPEND _formation_targets formation_${_module})
  get_target_property(_type formation_${_module} TYPE)
  if(_type STREQUAL "SHARED_LIBRARY" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(formation_${_module} PRIVATE -fno-semantic-interposition)  # calls inside stay direct
  endif()
endforeach()

install(TARGETS ${_formation_targets} EXPORT formationTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS formation RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(_module core controllers engine robots worlds render sweeps)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${_module}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()

install(EXPORT formationTargets NAMESPACE formation:: DESTINATION ${FORMATION_CMAKE_INSTALL_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/formationConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/formationConfig.cmake
                              INSTALL_DESTINATION ${FORMATION_CMAKE_INSTALL_DIR}
                              PATH_VARS FORMATION_DATA_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/formationConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/formationConfig.cmake ${PROJECT_BINARY_DIR}/formationConfigVersion.cmake
        DESTINATION ${FORMATION_CMAKE_INSTALL_DIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/robots/turtlebot3 DESTINATION ${FORMATION_DATA_INSTALL_DIR}/robots)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/worlds/ DESTINATION ${FORMATION_DATA_INSTALL_DIR}/worlds
        FILES_MATCHING PATTERN "*.yaml" PATTERN "include" EXCLUDE PATTERN "src" EXCLUDE)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/render/plots/plot_run.py ${PROJECT_SOURCE_DIR}/render/plots/robustness_report.py
                 ${PROJECT_SOURCE_DIR}/render/plots/regions_plot.py
        DESTINATION ${FORMATION_DATA_INSTALL_DIR}/plots)
install(FILES ${PROJECT_SOURCE_DIR}/render/plots/safe_write.py DESTINATION ${FORMATION_DATA_INSTALL_DIR}/plots)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")

# cpack -G DEB in the build folder: a .deb installing under /usr.
set(CPACK_PACKAGE_NAME formation)
set(CPACK_PACKAGE_VENDOR "formation testbed")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Leader-follower formation control testbed for differential-drive robots")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "formation testbed")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "ffmpeg, python3-matplotlib, libosmesa6, fonts-dejavu-core")
if(TARGET formation_python)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}), python3-numpy")
endif()
# To build against the headers and the CMake package.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libeigen3-dev, nlohmann-json3-dev")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
