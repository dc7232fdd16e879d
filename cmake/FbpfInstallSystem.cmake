# Runs at install time (cmake/FbpfInstall.cmake): the configuration, the systemd unit and the
# changelog, whose places depend on the install prefix in force now. GNUInstallDirs' rule for
# the configuration: a relative SYSCONFDIR is /etc for the prefixes / and /usr, else
# PREFIX/SYSCONFDIR.
function(fbpf_full_dir out dir)
  if(IS_ABSOLUTE "${dir}")
    set(full "${dir}")
  else()
    set(full "${CMAKE_INSTALL_PREFIX}/${dir}")
  endif()
  set(${out} "${full}" PARENT_SCOPE)
endfunction()

if(IS_ABSOLUTE "${FBPF_SYSCONFDIR}")
  set(sysconfdir "${FBPF_SYSCONFDIR}")
elseif(CMAKE_INSTALL_PREFIX STREQUAL "/" OR CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(sysconfdir "/etc")
else()
  set(sysconfdir "${CMAKE_INSTALL_PREFIX}/${FBPF_SYSCONFDIR}")
endif()
fbpf_full_dir(bindir "${FBPF_BINDIR}")
fbpf_full_dir(unitdir "${FBPF_SYSTEMD_UNITDIR}")
fbpf_full_dir(docdir "${FBPF_DOCDIR}")

# The changelog in Debian's format and place, compressed without a timestamp (gzip -n -9), as
# Debian policy 12.7 and lintian ask.
configure_file("${FBPF_SOURCE_DIR}/packaging/debian/changelog.in"
               "${FBPF_BINARY_DIR}/packaging/changelog" @ONLY)
execute_process(COMMAND gzip -n -9 -f "${FBPF_BINARY_DIR}/packaging/changelog"
                COMMAND_ERROR_IS_FATAL ANY)
file(INSTALL DESTINATION "${docdir}" TYPE FILE FILES "${FBPF_BINARY_DIR}/packaging/changelog.gz")

# file(INSTALL) puts $DESTDIR in front of these absolute paths and records them in the manifest.
file(INSTALL DESTINATION "${sysconfdir}/fbpf" TYPE FILE FILES "${FBPF_SOURCE_DIR}/config/fbpf.toml")

set(FBPF_FBPFD "${bindir}/fbpfd")
set(FBPF_CONFIG "${sysconfdir}/fbpf/fbpf.toml")
configure_file("${FBPF_SOURCE_DIR}/systemd/fbpfd.service.in"
               "${FBPF_BINARY_DIR}/systemd/fbpfd.service" @ONLY)
file(INSTALL DESTINATION "${unitdir}" TYPE FILE FILES "${FBPF_BINARY_DIR}/systemd/fbpfd.service")

# fbpfd@.service, one daemon per vehicle: its own lines, then fbpfd.service's hardening (what
# follows the marker up to [Install]), so that the two units cannot drift apart.
file(READ "${FBPF_SOURCE_DIR}/systemd/fbpfd.service.in" single_unit)
string(FIND "${single_unit}" "# fbpfd@.service shares the lines from here" shared_begin)
string(FIND "${single_unit}" "\n[Install]" shared_end)
if(shared_begin LESS 0 OR shared_end LESS shared_begin)
  message(FATAL_ERROR "systemd/fbpfd.service.in: no line \"fbpfd@.service shares the lines from "
                      "here\" before [Install]")
endif()
string(SUBSTRING "${single_unit}" ${shared_begin} -1 shared_tail)  # the marker line on
string(FIND "${shared_tail}" "\n" marker_eol)
math(EXPR shared_begin "${shared_begin} + ${marker_eol} + 1")
math(EXPR shared_length "${shared_end} + 1 - ${shared_begin}")
string(SUBSTRING "${single_unit}" ${shared_begin} ${shared_length} FBPF_SHARED_HARDENING)
set(FBPF_CONFIG_DIR "${sysconfdir}/fbpf")
configure_file("${FBPF_SOURCE_DIR}/systemd/fbpfd@.service.in"
               "${FBPF_BINARY_DIR}/systemd/fbpfd@.service" @ONLY)
file(INSTALL DESTINATION "${unitdir}" TYPE FILE FILES "${FBPF_BINARY_DIR}/systemd/fbpfd@.service")
