# gait: robot model, closed-chain kinematics, statics, gait search (pure C++17 + Eigen; no HAL, no MuJoCo).
add_library(crawl6_gait STATIC
  robot_description.cpp
  kinematics.cpp
  statics.cpp
)
target_include_directories(crawl6_gait PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_gait PUBLIC crawl6_eigen crawl6_units PRIVATE crawl6_json)

foreach(sub mjcf search)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
