# firmware: the crawl6d daemon. Depends on hal/ interfaces only; crawl6d_main.cpp is the one
# composition root that picks backends. Each block below belongs to one part of the daemon.

# Servo output mapping (angle -> pulse -> counts), pure.
add_library(crawl6_firmware_map STATIC servo_map.cpp)
target_link_libraries(crawl6_firmware_map PUBLIC crawl6_hal_core)

# --- core: the 50 Hz real-time core (loop, state machine, deadband, output, safety; the table
# interpolation it plays with is tables/interpolate.h of crawl6_tables) ---
add_library(crawl6_firmware_core STATIC
  timing_stats.cpp loop.cpp deadband.cpp controller.cpp output_stage.cpp safety.cpp rt_core.cpp
  calibration_limits.cpp drive.cpp)
target_include_directories(crawl6_firmware_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_firmware_core PUBLIC crawl6_firmware_map crawl6_tables crawl6_hal_core crawl6_units)

# --- io: config, calibration store, control protocol and socket, systemd notify, crawl6d ---
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)
find_library(SYSTEMD_LIBRARY systemd REQUIRED)
find_package(Threads REQUIRED)

# TOML config and calibration files (toml++ header-only; only these two TUs include it).
add_library(crawl6_firmware_config STATIC config.cpp config_fields.cpp calibration_store.cpp core_config.cpp)
target_include_directories(crawl6_firmware_config SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
target_link_libraries(crawl6_firmware_config PUBLIC crawl6_firmware_map crawl6_firmware_core PRIVATE crawl6_json)

# Control protocol (pure parser + formatting), socket server, systemd notification.
add_library(crawl6_firmware_control STATIC control_protocol.cpp control_socket.cpp sd_notify.cpp)
target_include_directories(crawl6_firmware_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crawl6_firmware_control PUBLIC crawl6_json PRIVATE ${SYSTEMD_LIBRARY} Threads::Threads)

# The daemon's request handling over the core (CoreCommandHandler, StatusCache).
add_library(crawl6_firmware_daemon STATIC command_handler.cpp)
target_link_libraries(crawl6_firmware_daemon PUBLIC crawl6_firmware_core crawl6_firmware_config
  crawl6_firmware_control Threads::Threads)

# crawl6d's gait tables: the generated set (target crawl6_tables_builtin, defining
# crawl6::tables::builtin_table_set() of tables/builtin_tables.h) when tables/ provides it, else
# tables/'s stand-only set (crawl6d_stand_only_tables). tables/ is configured after firmware/,
# hence the generator expression.

# The daemon: the one composition root, the only firmware file that sees hal/linux and hal/sim.
add_executable(crawl6d crawl6d_main.cpp)
target_link_libraries(crawl6d PRIVATE crawl6_firmware_daemon
  crawl6_hal_linux crawl6_hal_sim crawl6_cli11 Threads::Threads
  $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
