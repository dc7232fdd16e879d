# `cmake --install` and `make install`: every file in its FHS place (GNUInstallDirs).
#   bin/                         fbpfd, fbpfctl, fbpf
#   SYSCONFDIR/fbpf/fbpf.toml    the default configuration (/etc for a /usr or / prefix)
#   share/fbpf/                  arenas/, calibration/, sim.toml (its paths are beside it)
#   lib/systemd/system/          fbpfd.service (ExecStart names the installed fbpfd and fbpf.toml)
#   lib/sysusers.d/fbpf.conf     the system user and group fbpf
#   share/doc/fbpf/              copyright, changelog.gz (Debian policy 12.5, 12.7)
#   lib/udev/rules.d/            the device rules (Crazyradio, Crazyflie, capture card)
# systemd searches /usr/lib and /usr/local/lib for units and sysusers.d; udev reads rules from
# /usr/lib/udev/rules.d and /etc/udev/rules.d only, so a /usr/local install copies the rules to
# /etc/udev/rules.d by hand (README). No tmpfiles.d entry: RuntimeDirectory=, LogsDirectory= and
# StateDirectory= make the service's directories.
include(GNUInstallDirs)

set(FBPF_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING "systemd system units (relative: under the prefix)")
set(FBPF_SYSUSERSDIR "lib/sysusers.d" CACHE STRING "sysusers.d entries (relative: under the prefix)")
set(FBPF_UDEV_RULESDIR "lib/udev/rules.d" CACHE STRING "udev rules (relative: under the prefix)")
# The Debian package's Maintainer and the changelog's signature. fbpf has no public address yet:
# the default is in the reserved .invalid domain (RFC 2606), which lintian accepts as a mail
# host; a distributor sets a real one with -DFBPF_PACKAGE_MAINTAINER="Name <address>".
set(FBPF_PACKAGE_MAINTAINER "fbpf maintainers <fbpf@fbpf.invalid>" CACHE STRING
    "The Debian package's Maintainer (and the changelog's signature)")

install(TARGETS fbpfd fbpfctl fbpf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY config/arenas config/calibration DESTINATION ${CMAKE_INSTALL_DATADIR}/fbpf)
install(FILES config/sim.toml DESTINATION ${CMAKE_INSTALL_DATADIR}/fbpf)
install(FILES systemd/fbpf.sysusers DESTINATION ${FBPF_SYSUSERSDIR} RENAME fbpf.conf)
install(FILES systemd/70-fbpf.rules DESTINATION ${FBPF_UDEV_RULESDIR})
install(FILES packaging/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The configuration directory and the unit's paths follow the prefix given at install time
# (`cmake --install build --prefix /usr` after configuring for /usr/local gives /etc and
# /usr/bin/fbpfd), so they are worked out by a script that runs at install time.
install(CODE "
  set(FBPF_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(FBPF_BINARY_DIR \"${PROJECT_BINARY_DIR}\")
  set(FBPF_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")
  set(FBPF_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(FBPF_SYSTEMD_UNITDIR \"${FBPF_SYSTEMD_UNITDIR}\")
  set(FBPF_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  set(PROJECT_VERSION \"${PROJECT_VERSION}\")
  set(FBPF_PACKAGE_MAINTAINER \"${FBPF_PACKAGE_MAINTAINER}\")
")
install(SCRIPT cmake/FbpfInstallSystem.cmake)
