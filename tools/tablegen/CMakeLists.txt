# crawl6-tablegen: host tool that writes the daemon's gait tables from the gait search.
if(CMAKE_CROSSCOMPILING)
  return()
endif()
add_library(crawl6_tablegen STATIC
  search_driver.cpp selection_json.cpp routes_grid.cpp routes_direct.cpp routes_play.cpp routes_plan.cpp routes_switch.cpp keyframes.cpp generate.cpp
  emit_cpp.cpp robustness_report.cpp)
target_include_directories(crawl6_tablegen PUBLIC ${PROJECT_SOURCE_DIR})
# tables/ only: the format and the daemon's own interpolation, not the firmware.
target_link_libraries(crawl6_tablegen PUBLIC crawl6_gait_search crawl6_tables PRIVATE crawl6_json)
# select's calibration check: crawl6d's own start-up check (firmware/calibration_limits) on each
# candidate, kept apart so the generator itself stays free of the firmware.
add_library(crawl6_tablegen_calibration STATIC calibration_check.cpp)
target_link_libraries(crawl6_tablegen_calibration PUBLIC crawl6_tablegen crawl6_firmware_core crawl6_firmware_config)
add_executable(crawl6-tablegen crawl6_tablegen.cpp)
target_link_libraries(crawl6-tablegen PRIVATE crawl6_tablegen crawl6_tablegen_calibration crawl6_gait_progress crawl6_cli11)
