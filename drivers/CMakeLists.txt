# The only code that touches devices, sockets and the OS: the platform layer every driver uses,
# then one interface per device kind.
add_subdirectory(platform)
foreach(kind camera radio mocap)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/CMakeLists.txt)
    add_subdirectory(${kind})
  endif()
endforeach()
