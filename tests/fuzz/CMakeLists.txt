# libFuzzer harnesses (make fuzz): built only in the clang build with CRAWL6_FUZZ=ON
# (build/fuzz), where every target is compiled with -fsanitize=fuzzer-no-link,address,undefined.
function(crawl6_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

crawl6_add_fuzzer(fuzz_control_protocol LIBS crawl6_firmware_control)
crawl6_add_fuzzer(fuzz_config LIBS crawl6_firmware_config)
crawl6_add_fuzzer(fuzz_calibration LIBS crawl6_firmware_config crawl6_firmware_core crawl6_hal_sim crawl6_json)
crawl6_add_fuzzer(fuzz_gait_table LIBS crawl6_firmware_core)
# fuzz_config writes numbers with config_fields.h, which includes toml++ (firmware/CMakeLists.txt).
target_include_directories(fuzz_config SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})

add_custom_target(fuzzers DEPENDS fuzz_control_protocol fuzz_config fuzz_calibration fuzz_gait_table)
