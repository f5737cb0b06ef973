# gait/search: the thesis's parameter-space gait search (chapter 3): configuration grid and table,
# sample evaluation, path evaluation. Pure C++17 + Eigen; no HAL, no MuJoCo.
find_package(Threads REQUIRED)
add_library(crawl6_gait_search STATIC
  grid.cpp
  config_table.cpp
  config_eval.cpp
  sample_eval.cpp
  stance_solver.cpp
  path_eval.cpp
  robustness.cpp
)
target_include_directories(crawl6_gait_search PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_gait_search PUBLIC crawl6_gait crawl6_eigen Threads::Threads)
