# Helpers that keep every target of fbpf alike: warnings on our code only, sanitizers from the
# preset, `fbpf::` aliases, tests with labels.

add_library(fbpf_build_flags INTERFACE)
add_library(fbpf::build_flags ALIAS fbpf_build_flags)
if(PROJECT_IS_TOP_LEVEL)
  target_compile_options(fbpf_build_flags INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wdouble-promotion
    -Wformat=2 -Wimplicit-fallthrough
    # Designated initializers leave defaulted members out on purpose.
    -Wno-missing-field-initializers)
  if(FBPF_WERROR)
    target_compile_options(fbpf_build_flags INTERFACE -Werror)
  endif()
endif()
if(FBPF_FUZZ)
  # Every library of the fuzz build carries coverage for libFuzzer; the targets link the driver.
  target_compile_options(fbpf_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(FBPF_SANITIZE)
  target_compile_options(fbpf_build_flags INTERFACE -fsanitize=${FBPF_SANITIZE} -fno-omit-frame-pointer
                                                    -fno-sanitize-recover=all)
  target_link_options(fbpf_build_flags INTERFACE -fsanitize=${FBPF_SANITIZE})
endif()

# fbpf_add_subdirectories([dir ...]): add_subdirectory() for each named folder that has a
# CMakeLists.txt, in the order given; with no names, for every such folder (alphabetical).
function(fbpf_add_subdirectories)
  set(dirs ${ARGN})
  if(NOT dirs)
    file(GLOB dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  endif()
  foreach(dir IN LISTS dirs)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endfunction()

# fbpf_library(NAME <name> [SOURCES ...] [PUBLIC ...] [PRIVATE ...])
# Builds target fbpf_<name> with alias fbpf::<name>. Headers are included as
# "core/fbpf/potential_field.hpp" etc.: the project root is the include root.
function(fbpf_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  if(ARG_SOURCES)
    add_library(fbpf_${ARG_NAME} STATIC ${ARG_SOURCES})
    target_include_directories(fbpf_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(fbpf_${ARG_NAME} PUBLIC ${ARG_PUBLIC} PRIVATE fbpf::build_flags ${ARG_PRIVATE})
  else()
    add_library(fbpf_${ARG_NAME} INTERFACE)
    target_include_directories(fbpf_${ARG_NAME} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(fbpf_${ARG_NAME} INTERFACE ${ARG_PUBLIC})
  endif()
  add_library(fbpf::${ARG_NAME} ALIAS fbpf_${ARG_NAME})
endfunction()

# fbpf_executable(NAME <name> SOURCES ... [LIBS ...])
function(fbpf_executable)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE fbpf::build_flags ${ARG_LIBS})
endfunction()

# fbpf_test(NAME <name> SOURCES ... [LIBS ...] [LABELS unit|integration|slow|threads|umockdev ...]
#           [WRAPPER cmd...] [TIMEOUT s] [ENVIRONMENT K=V ...] [DEPENDS target ...])
# DEPENDS names executables the test runs (for example the `fbpf` tool), so that building a
# suite's aggregate target builds them too.
# One GoogleTest executable, run as one CTest test carrying the labels.
# Label `threads` marks tests that the TSan build runs; `unit` ones run under ASan+UBSan.
function(fbpf_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;WRAPPER;ENVIRONMENT;DEPENDS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE fbpf::build_flags GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_compile_definitions(${ARG_NAME} PRIVATE
    FBPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FBPF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # One CTest test per executable: the labels and the environment stay proper lists, and a
  # failing case is named in the GoogleTest output that --output-on-failure prints.
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_WRAPPER} $<TARGET_FILE:${ARG_NAME}>)
  set(env "FBPF_BINARY_DIR=${PROJECT_BINARY_DIR}" ${ARG_ENVIRONMENT})
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
                       ENVIRONMENT "${env}")
  if(ARG_DEPENDS)
    add_dependencies(${ARG_NAME} ${ARG_DEPENDS})
  endif()
  foreach(label IN LISTS ARG_LABELS)
    set_property(GLOBAL APPEND PROPERTY FBPF_TESTS_${label} ${ARG_NAME})
  endforeach()
  set_property(GLOBAL APPEND PROPERTY FBPF_TESTS_all ${ARG_NAME})
endfunction()

# fbpf_bench(NAME <name> SOURCES ... [LIBS ...]): a Google Benchmark program. Every benchmark
# program ends its output with one `summary: key=value ...` line (bench/summary.hpp).
function(fbpf_bench)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE fbpf::build_flags benchmark::benchmark ${ARG_LIBS})
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY FBPF_BENCHES ${ARG_NAME})
endfunction()

# fbpf_fuzz(NAME <name> SOURCES ... [LIBS ...] [CORPUS dir] [RUNS n])
# A libFuzzer target (clang only: the `fuzz` preset). A CTest test (label `fuzz`) runs it for
# RUNS inputs (default 20000) from the seed CORPUS; outside the fuzz preset nothing is built.
function(fbpf_fuzz)
  cmake_parse_arguments(ARG "" "NAME;CORPUS;RUNS" "SOURCES;LIBS" ${ARGN})
  if(NOT FBPF_FUZZ)
    return()
  endif()
  if(NOT ARG_RUNS)
    set(ARG_RUNS 20000)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE fbpf::build_flags ${ARG_LIBS})
  target_link_options(${ARG_NAME} PRIVATE -fsanitize=fuzzer)
  set(corpus_args "")
  if(ARG_CORPUS)
    # libFuzzer writes new inputs into the first corpus directory: give it a scratch one first.
    set(scratch ${CMAKE_CURRENT_BINARY_DIR}/${ARG_NAME}_corpus)
    file(MAKE_DIRECTORY ${scratch})
    set(corpus_args ${scratch} ${ARG_CORPUS})
  endif()
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME} -runs=${ARG_RUNS} -max_total_time=120 ${corpus_args})
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS fuzz TIMEOUT 300)
  set_property(GLOBAL APPEND PROPERTY FBPF_TESTS_fuzz ${ARG_NAME})
endfunction()

# Aggregate targets: `tests_unit`, `tests_threads`, `tests_all`, `benches` build only what a
# suite needs (the sanitizer presets build just their test executables).
function(fbpf_finish_test_targets)
  foreach(label unit integration slow threads umockdev fuzz all)
    get_property(targets GLOBAL PROPERTY FBPF_TESTS_${label})
    add_custom_target(tests_${label})
    if(targets)
      add_dependencies(tests_${label} ${targets})
    endif()
  endforeach()
  get_property(benches GLOBAL PROPERTY FBPF_BENCHES)
  add_custom_target(benches)
  if(benches)
    add_dependencies(benches ${benches})
  endif()
endfunction()
