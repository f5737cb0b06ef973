# Benchmarks run by `make bench`: every executable named bench_* of the host build. The armhf
# build has only bench_daemon, whose --ticks-only mode the host bench_daemon runs under qemu-arm
# to count guest instructions per tick.

# --- core: crawl6d real-time core (tick time, deadband naive vs shaped, real loop period error,
# instructions per tick: x86 under callgrind, armhf under qemu-arm with the qemu_insn_count plugin) ---
add_executable(bench_daemon bench_daemon.cpp)
target_link_libraries(bench_daemon PRIVATE crawl6_firmware_core crawl6_hal_sim crawl6_hal_linux)
if(CMAKE_CROSSCOMPILING)
  return()
endif()
find_program(CRAWL6_VALGRIND valgrind)
find_program(CRAWL6_BENCH_QEMU_ARM qemu-arm)
set(valgrind "")
if(CRAWL6_VALGRIND AND NOT CRAWL6_SANITIZE)  # valgrind cannot run AddressSanitizer binaries
  set(valgrind ${CRAWL6_VALGRIND})
endif()
set(insn_plugin "")
if(CRAWL6_BENCH_QEMU_ARM AND NOT CRAWL6_SANITIZE)
  # Loaded into qemu-arm (a host process): a plain C module, never sanitized.
  add_library(qemu_insn_count MODULE qemu_insn_count.c)
  set_target_properties(qemu_insn_count PROPERTIES C_VISIBILITY_PRESET hidden)
  add_dependencies(bench_daemon qemu_insn_count)
  set(insn_plugin $<TARGET_FILE:qemu_insn_count>)
endif()
target_compile_definitions(bench_daemon PRIVATE
  CRAWL6_VALGRIND="${valgrind}"
  CRAWL6_QEMU_ARM="$<$<BOOL:${CRAWL6_BENCH_QEMU_ARM}>:${CRAWL6_BENCH_QEMU_ARM}>"
  CRAWL6_QEMU_INSN_PLUGIN="${insn_plugin}")

# --- socket: a new client's stop latency while 8 clients idle and/or one pipelines 500 lines ---
add_executable(bench_control_socket bench_control_socket.cpp)
target_link_libraries(bench_control_socket PRIVATE crawl6_firmware_control)

# --- kin: closed-chain FK and transition-point IK (warm vs home start, nested FD-Jacobian baseline) ---
add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE crawl6_gait)
target_compile_definitions(bench_kinematics PRIVATE CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

# --- search: gait search (full 9^6 configuration evaluation, foot error, sample and path evaluation) ---
if(TARGET crawl6_gait_search)
  add_executable(bench_search bench_search.cpp)
  target_link_libraries(bench_search PRIVATE crawl6_gait_search)
  target_compile_definitions(bench_search PRIVATE CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()

# --- sim: real-time factor of the full host simulation at 1e-4 s vs bare mj_step (goal >= 4x) ---
if(TARGET crawl6_host_sim AND TARGET crawl6d_stand_only_tables)
  add_executable(bench_sim bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE crawl6_host_sim
    $<IF:$<TARGET_EXISTS:crawl6_tables_builtin>,crawl6_tables_builtin,crawl6d_stand_only_tables>)
  target_compile_definitions(bench_sim PRIVATE CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()

# --- lead: our IK vs MuJoCo weld-to-mocap settling as in the thesis, same 1,000 configurations
# sampled across the grid (50 fixed-seed snake-order runs), MuJoCo on 2 threads ---
if(TARGET crawl6_host_sim AND TARGET crawl6_mjcf)
  add_executable(bench_ik_vs_mujoco bench_ik_vs_mujoco.cpp)
  target_link_libraries(bench_ik_vs_mujoco PRIVATE crawl6_host_sim crawl6_mjcf crawl6_gait_search crawl6_gait)
  target_compile_definitions(bench_ik_vs_mujoco PRIVATE CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
endif()

# --- campaign: crawl6-campaign runs per minute on 1 and 2 MPI ranks, same runs (goal >= 1.8x) ---
if(TARGET crawl6-campaign)
  add_executable(bench_campaign bench_campaign.cpp)
  target_compile_definitions(bench_campaign PRIVATE CRAWL6_CAMPAIGN_EXE="$<TARGET_FILE:crawl6-campaign>"
    CRAWL6_MPIEXEC="${CRAWL6_MPIEXEC}" CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
  add_dependencies(bench_campaign crawl6-campaign)
endif()
