# Wire codecs, bytes <-> structs: one subdirectory per protocol.
file(GLOB protocols LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(protocol IN LISTS protocols)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${protocol}/CMakeLists.txt)
    add_subdirectory(${protocol})
  endif()
endforeach()
