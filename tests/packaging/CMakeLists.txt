# Packaging tests: install the package into the build tree, then build two downstream projects,
# one with find_package(aeromanip) against the installed copy and one with add_subdirectory().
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
