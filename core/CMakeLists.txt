# Pure C++: no I/O, no clock reads, no threads of their own, no logging sinks.
foreach(module common fbpf vision control rt proto adapters sim log)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
