# gait: robot model, closed-chain kinematics, statics, gait search (pure C++17 + Eigen; no HAL, no MuJoCo).
add_library(crawl6_gait STATIC
  robot_description.cpp
  kinematics.cpp
  statics.cpp
)
# The IK's Newton iterations and the statics checks are where the grid search (and every other
# search) spends its time: -O3 unrolls and vectorises them further (no reassociation, so the same
# bits as -O2; bench_search compares the records), ~12 % faster on the 9^6 grid.
set_source_files_properties(kinematics.cpp statics.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
target_include_directories(crawl6_gait PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_gait PUBLIC crawl6_eigen crawl6_units PRIVATE crawl6_json)

foreach(sub mjcf search)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
