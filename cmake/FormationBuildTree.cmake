# find_package(formation) against this build tree, without installing:
#   cmake -S examples/custom_law -B ... -Dformation_DIR=<build>/build-tree-package
# gives formation::core and formation::controllers, what a law plugin links
# (the law API headers from the source tree, the libraries from this build).
set(FORMATION_BUILD_TREE_PACKAGE ${PROJECT_BINARY_DIR}/build-tree-package)
set_target_properties(formation_core PROPERTIES EXPORT_NAME core)
set_target_properties(formation_controllers PROPERTIES EXPORT_NAME controllers)
export(TARGETS formation_core formation_controllers NAMESPACE formation::
       FILE ${FORMATION_BUILD_TREE_PACKAGE}/formationTargets.cmake)
configure_file(${CMAKE_CURRENT_LIST_DIR}/formationBuildTreeConfig.cmake.in
               ${FORMATION_BUILD_TREE_PACKAGE}/formationConfig.cmake @ONLY)
include(CMakePackageConfigHelpers)
write_basic_package_version_file(${FORMATION_BUILD_TREE_PACKAGE}/formationConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
