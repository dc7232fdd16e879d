# `cmake --install` into a DESTDIR with prefix /usr: the tree in its FHS places, the unit naming
# the installed paths, and the installed fbpfd accepting the installed configuration.
add_test(NAME test_install
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/destdir)
# Both install the build tree, whose install script writes build/systemd/fbpfd.service: one at a
# time.
set_tests_properties(test_install PROPERTIES LABELS integration TIMEOUT 120 RESOURCE_LOCK fbpf_install)
# The Debian package (`make package`): dependencies, conffile, maintainer scripts.
add_test(NAME test_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/package)
set_tests_properties(test_package PROPERTIES LABELS integration TIMEOUT 300 RESOURCE_LOCK fbpf_install)
