# The only code that touches devices and sockets; one interface per device kind.
foreach(kind platform camera radio mocap)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/CMakeLists.txt)
    add_subdirectory(${kind})
  endif()
endforeach()
