# tools: host and target command-line tools, each in its own subfolder.
foreach(sub gait ctl tablegen deb design)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
