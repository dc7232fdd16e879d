# Unit tests mirror core/ (unit/<module>), driver tests use fakes (drivers/), integration tests
# run whole programs (integration/), fuzz targets build with clang (fuzz/).
foreach(dir unit drivers integration fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
