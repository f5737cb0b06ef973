# crawl6-gait: host command-line front end of the gait search (gait/search).
if(CMAKE_CROSSCOMPILING)
  return()
endif()
# The progress line apart, so its test links it without the command-line front end.
add_library(crawl6_gait_progress STATIC progress.cpp)
target_include_directories(crawl6_gait_progress PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(crawl6-gait crawl6_gait.cpp path_commands.cpp)
# crawl6_tablegen: the selection file and the robustness report of `crawl6-gait robustness`.
target_link_libraries(crawl6-gait PRIVATE crawl6_gait_search crawl6_gait_progress crawl6_tablegen crawl6_cli11)
