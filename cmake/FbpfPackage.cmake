# `make package` (cpack in the build tree): a Debian package of what `cmake --install` installs,
# with prefix /usr (so the configuration is /etc/fbpf/fbpf.toml, a conffile). Runtime
# dependencies are computed by dpkg-shlibdeps; the maintainer scripts (packaging/debian) only
# create the user, reload udev's rules and systemd's units: the service is not started.
# packaging/debian/conffiles keeps a changed /etc/fbpf/fbpf.toml across upgrades.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME fbpf)
set(CPACK_PACKAGE_VENDOR "fbpf")
# FBPF_PACKAGE_MAINTAINER: cmake/FbpfInstall.cmake (the changelog it installs is signed by it).
set(CPACK_PACKAGE_CONTACT "${FBPF_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Feature Based Potential Field flight control of a Crazyflie")
set(CPACK_PACKAGE_DESCRIPTION
    "fbpfd flies a Crazyflie with a downward camera through feature-rich regions
of the floor (the Feature Based Potential Field), from motion capture
(OptiTrack NatNet), the camera and a Crazyradio. It runs as a systemd service
(fbpfd.service) commanded with fbpfctl; fbpf holds the tools: radio, NatNet
and vision checks, a simulator and the paper's experiments.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# systemd-sysusers and udevadm, run by postinst.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, udev")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/debian/conffiles
    ${PROJECT_SOURCE_DIR}/packaging/debian/postinst
    ${PROJECT_SOURCE_DIR}/packaging/debian/prerm
    ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
