# Tests of firmware/. Each part of the daemon appends its own block.
crawl6_add_test(test_servo_map SOURCES test_servo_map.cpp LIBS crawl6_firmware_map)

# --- core: real-time core (loop, deadband, controller, output, safety) ---
foreach(t loop deadband controller output_stage rt_core fault_campaign drive)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp)
    crawl6_add_test(test_${t} SOURCES test_${t}.cpp LIBS crawl6_firmware_core crawl6_hal_sim)
  endif()
endforeach()
# The controller on the tables crawl6d links (generated, or the stand-only set).
crawl6_add_test(test_controller_builtin SOURCES test_controller_builtin.cpp
                LIBS crawl6_firmware_core
                     $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
# The drive mapping on the tables crawl6d links.
crawl6_add_test(test_drive_builtin SOURCES test_drive_builtin.cpp
                LIBS crawl6_firmware_core
                     $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
# Calibrations against the tables crawl6d links and a hand-made fixture.
crawl6_add_test(test_calibration_limits SOURCES test_calibration_limits.cpp
                LIBS crawl6_firmware_core crawl6_firmware_config
                     $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
# The daemon's request handler in process, the core ticked by a second thread.
crawl6_add_test(test_command_handler SOURCES test_command_handler.cpp HOST_ONLY
                LIBS crawl6_firmware_daemon crawl6_hal_sim)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_rt_core_threads.cpp)
  crawl6_add_test(test_rt_core_threads SOURCES test_rt_core_threads.cpp
                  LIBS crawl6_firmware_core crawl6_hal_sim)
endif()

# --- io: config, calibration store, control protocol/socket, systemd notify, service unit ---
crawl6_add_test(test_config SOURCES test_config.cpp LIBS crawl6_firmware_config crawl6_firmware_control crawl6_gait)
crawl6_add_test(test_calibration_store SOURCES test_calibration_store.cpp
                LIBS crawl6_firmware_config crawl6_gait WRAP write fsync rename)
crawl6_add_test(test_control_protocol SOURCES test_control_protocol.cpp LIBS crawl6_firmware_control)
crawl6_add_test(test_control_socket SOURCES test_control_socket.cpp LIBS crawl6_firmware_control)
crawl6_add_test(test_sd_notify SOURCES test_sd_notify.cpp LIBS crawl6_firmware_control)
# crawl6d end to end (spawns the host binary) and the systemd unit: host only.
if(NOT CMAKE_CROSSCOMPILING)
  crawl6_add_test(test_daemon SOURCES test_daemon.cpp HOST_ONLY
                  LIBS crawl6_firmware_config crawl6_firmware_control crawl6_gait crawl6_json
                       $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
  target_compile_definitions(test_daemon PRIVATE CRAWL6D_PATH="$<TARGET_FILE:crawl6d>")
  add_dependencies(test_daemon crawl6d)
  # The process-level part of the fault campaign: signals and kill -9 against crawl6d.
  crawl6_add_test(test_daemon_signals SOURCES test_daemon_signals.cpp HOST_ONLY
                  LIBS crawl6_firmware_config crawl6_firmware_control crawl6_json
                       $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
  target_compile_definitions(test_daemon_signals PRIVATE CRAWL6D_PATH="$<TARGET_FILE:crawl6d>")
  add_dependencies(test_daemon_signals crawl6d)
  crawl6_add_test(test_service_unit SOURCES test_service_unit.cpp HOST_ONLY LIBS crawl6_firmware_config)
  target_compile_definitions(test_service_unit PRIVATE CRAWL6D_PATH="$<TARGET_FILE:crawl6d>"
                                                       CRAWL6CTL_PATH="$<TARGET_FILE:crawl6ctl>")
  add_dependencies(test_service_unit crawl6d crawl6ctl)
endif()
