# Man pages and bash completion for fbpf, fbpfd and fbpfctl, generated at build time by the
# executables themselves (`--man-page`, `--bash-completion`; daemon/common/cli_reference.hpp), so
# they say what `--help` says. Installed to share/man/man1 (gzipped, -n for a reproducible file, as
# Debian policy §12.1 asks) and bash-completion's directory.
set(FBPF_BASH_COMPLETIONDIR "${CMAKE_INSTALL_DATADIR}/bash-completion/completions"
    CACHE STRING "bash completion scripts (relative: under the prefix)")
set(fbpf_reference_dir ${PROJECT_BINARY_DIR}/reference)
set(fbpf_reference_outputs)
foreach(tool fbpf fbpfd fbpfctl)
  set(page ${fbpf_reference_dir}/man1/${tool}.1)
  set(completion ${fbpf_reference_dir}/completions/${tool})
  add_custom_command(
    OUTPUT ${page} ${page}.gz ${completion}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${fbpf_reference_dir}/man1 ${fbpf_reference_dir}/completions
    COMMAND sh -c "\"$1\" --man-page > \"$2\" && gzip -9nc \"$2\" > \"$2.gz\" && \"$1\" --bash-completion > \"$3\"" sh
            $<TARGET_FILE:${tool}> ${page} ${completion}
    DEPENDS ${tool}
    COMMENT "Man page and bash completion of ${tool}"
    VERBATIM)
  list(APPEND fbpf_reference_outputs ${page} ${page}.gz ${completion})
  install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  install(FILES ${completion} DESTINATION ${FBPF_BASH_COMPLETIONDIR})
endforeach()
add_custom_target(fbpf_reference ALL DEPENDS ${fbpf_reference_outputs})
