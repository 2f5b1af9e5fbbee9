# Install rules, the CMake package, the pkg-config file, man pages, bash completion and the
# Debian package.
#
# Installs the binaries (gallop; gallopd with GALLOP_BUILD_SERVER), the core libraries (static)
# with their headers under include/gallop/ (code includes "core/method.h" as in this tree), the
# package GallopConfig.cmake (find_package(Gallop): targets gallop::types, gallop::io,
# gallop::options, gallop::analysis, gallop::similarity, gallop::pipeline, gallop::method,
# gallop::synthetic and gallop::gallop, which links them all) and gallop.pc. `cpack -G DEB` in the build folder makes a
# .deb of the same files.
include(CMakePackageConfigHelpers)

set(GALLOP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/Gallop)
set(gallop_core_libraries types io options analysis similarity pipeline method synthetic)

add_library(gallop_all INTERFACE)
foreach(name IN LISTS gallop_core_libraries)
  set_target_properties(gallop_${name} PROPERTIES EXPORT_NAME ${name})
  target_link_libraries(gallop_all INTERFACE gallop_${name})
endforeach()
set_target_properties(gallop_all PROPERTIES EXPORT_NAME gallop)
list(TRANSFORM gallop_core_libraries PREPEND gallop_ OUTPUT_VARIABLE gallop_core_targets)

# Each library installs its own headers (gallop_headers in core/CMakeLists.txt).
install(TARGETS ${gallop_core_targets} gallop_all EXPORT GallopTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gallop
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/gallop)
install(EXPORT GallopTargets NAMESPACE gallop:: DESTINATION ${GALLOP_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/GallopConfig.cmake.in
  ${PROJECT_BINARY_DIR}/GallopConfig.cmake INSTALL_DESTINATION ${GALLOP_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/GallopConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/GallopConfig.cmake ${PROJECT_BINARY_DIR}/GallopConfigVersion.cmake
  DESTINATION ${GALLOP_INSTALL_CMAKEDIR})

# The .pc finds its prefix from its own folder, so an install moved with --prefix still works.
file(RELATIVE_PATH gallop_pc_to_prefix /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(${PROJECT_SOURCE_DIR}/cmake/gallop.pc.in ${PROJECT_BINARY_DIR}/gallop.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/gallop.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

set(gallop_programs gallop)
if(GALLOP_BUILD_SERVER)
  list(APPEND gallop_programs gallopd)
endif()
install(TARGETS ${gallop_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE
              ${PROJECT_SOURCE_DIR}/CHANGELOG.md
  DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# Man pages from each program's --help and --version (help2man), when help2man is there.
find_program(HELP2MAN help2man)
set(gallop_man_name_gallop "finds deforming-mesh animations that move alike")
set(gallop_man_name_gallopd "the Gallop motion-search gRPC service")
if(HELP2MAN)
  foreach(program IN LISTS gallop_programs)
    set(page ${PROJECT_BINARY_DIR}/man/${program}.1)
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
      COMMAND ${HELP2MAN} --no-info --no-discard-stderr --output=${page}
              "--name=${gallop_man_name_${program}}" $<TARGET_FILE:${program}>
      DEPENDS ${program} VERBATIM)
    list(APPEND gallop_man_pages ${page})
  endforeach()
  add_custom_target(gallop_man_pages ALL DEPENDS ${gallop_man_pages})
  install(FILES ${gallop_man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "help2man not found: no man pages")
endif()

# Bash completion (`gallop completion bash`), under both names: bash-completion loads a
# command's file when that command is first completed; the script completes gallop and gallopd.
set(gallop_completion ${PROJECT_BINARY_DIR}/completions/gallop)
add_custom_command(OUTPUT ${gallop_completion}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/completions
  COMMAND sh -c "\"$1\" completion bash > \"$2\"" sh $<TARGET_FILE:gallop> ${gallop_completion}
  DEPENDS gallop VERBATIM)
add_custom_target(gallop_completion ALL DEPENDS ${gallop_completion})
foreach(program IN LISTS gallop_programs)
  install(FILES ${gallop_completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
          RENAME ${program})
endforeach()

set(CPACK_PACKAGE_NAME gallop)
set(CPACK_PACKAGE_VENDOR "Gallop")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Finds deforming-mesh animations that move alike")
set(CPACK_PACKAGE_CONTACT "Gallop maintainers <gallop@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
# Runtime libraries of the binaries from dpkg-shlibdeps; the development files need these too.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev, libabsl-dev, libdraco-dev, libassimp-dev")
# What the Python client (clients/python) imports and runs; the programs work without them.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-grpcio, python3-protobuf, python3-numpy, draco")
include(CPack)
