# crawl6ctl: command-line client of crawl6d's control socket, plus --direct PCA9685 bring-up.
# crawl6_ctl holds everything but main() so tests/tools can run the client in-process.
add_library(crawl6_ctl STATIC ctl_client.cpp ctl_format.cpp ctl_keys.cpp ctl_drive.cpp ctl_app.cpp ctl_direct.cpp)
target_include_directories(crawl6_ctl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_ctl
  PUBLIC crawl6_firmware_control crawl6_firmware_config crawl6_hal_core
  PRIVATE crawl6_cli11 crawl6_json crawl6_hal_linux)

add_executable(crawl6ctl main.cpp)
target_link_libraries(crawl6ctl PRIVATE crawl6_ctl)
