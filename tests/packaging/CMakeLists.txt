# Packaging tests: install the package into the build tree, then build downstream projects: one
# with find_package(aeromanip) against the installed copy, one with add_subdirectory(), and a
# Makefile one with `pkg-config --cflags aeromanip` against the installed copy.
set(pkg_prefix ${CMAKE_BINARY_DIR}/packaging/install)
add_test(NAME packaging:install
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${pkg_prefix})
set_tests_properties(packaging:install PROPERTIES FIXTURES_SETUP aeromanip_installed
                     LABELS packaging)

add_test(NAME packaging:find_package_consumer
  COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
          ${CMAKE_CURRENT_SOURCE_DIR}/find_package_consumer
          ${CMAKE_BINARY_DIR}/packaging/find_package_consumer
          --build-generator ${CMAKE_GENERATOR}
          --build-options -DCMAKE_PREFIX_PATH=${pkg_prefix} -DCMAKE_BUILD_TYPE=Release
          --test-command consumer)
set_tests_properties(packaging:find_package_consumer PROPERTIES
                     FIXTURES_REQUIRED aeromanip_installed LABELS packaging)

add_test(NAME packaging:add_subdirectory_consumer
  COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
          ${CMAKE_CURRENT_SOURCE_DIR}/subdirectory_consumer
          ${CMAKE_BINARY_DIR}/packaging/subdirectory_consumer
          --build-generator ${CMAKE_GENERATOR}
          --build-options -DAEROMANIP_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DCMAKE_BUILD_TYPE=Release
          --test-command consumer)
set_tests_properties(packaging:add_subdirectory_consumer PROPERTIES LABELS packaging)

# A Makefile consumer that takes its flags from the installed aeromanip.pc (PKG_CONFIG_PATH set to
# the install prefix's share/pkgconfig only).
find_program(AEROMANIP_MAKE NAMES gmake make)
find_program(AEROMANIP_PKG_CONFIG pkg-config)
if(AEROMANIP_MAKE AND AEROMANIP_PKG_CONFIG)
  set(pc_build ${CMAKE_BINARY_DIR}/packaging/pkgconfig_consumer)
  file(MAKE_DIRECTORY ${pc_build})
  add_test(NAME packaging:pkgconfig_consumer
    COMMAND ${CMAKE_COMMAND} -E env PKG_CONFIG_PATH=${pkg_prefix}/${CMAKE_INSTALL_DATADIR}/pkgconfig
            ${AEROMANIP_MAKE} -B -f ${CMAKE_CURRENT_SOURCE_DIR}/pkgconfig_consumer/Makefile
            SRCDIR=${CMAKE_CURRENT_SOURCE_DIR} CXX=${CMAKE_CXX_COMPILER}
            PKG_CONFIG=${AEROMANIP_PKG_CONFIG} check
    WORKING_DIRECTORY ${pc_build})
  set_tests_properties(packaging:pkgconfig_consumer PROPERTIES
                       FIXTURES_REQUIRED aeromanip_installed LABELS packaging)
else()
  message(STATUS "aeromanip: make or pkg-config absent, packaging:pkgconfig_consumer skipped")
endif()
