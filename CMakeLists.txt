# crawl6: host and armhf build of the daemon, HAL, gait library, simulation and tools.
cmake_minimum_required(VERSION 3.18)
project(crawl6 VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

add_compile_options(-Wall -Wextra -Werror)

option(CRAWL6_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(CRAWL6_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer harnesses of tests/fuzz (make fuzz, build/fuzz): clang only, and every target
# instrumented so the harnesses see coverage inside the loaders. No NDEBUG (Debug): toml++'s
# own assertions stay live; -O1 for speed.
option(CRAWL6_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang only)" OFF)
if(CRAWL6_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CRAWL6_FUZZ needs clang (-fsanitize=fuzzer): configure with CC=clang CXX=clang++")
  endif()
  add_compile_options(-O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Third-party pieces, all from Debian (see README "Dependencies").
find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATH_SUFFIXES eigen3 REQUIRED)
find_path(CMOCKA_INCLUDE_DIR cmocka.h REQUIRED)
find_library(CMOCKA_LIBRARY cmocka REQUIRED)
find_path(GPIOD_INCLUDE_DIR gpiod.h REQUIRED)
find_library(GPIOD_LIBRARY gpiod REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)

# MuJoCo is a host-only dependency: the robot never simulates itself.
set(CRAWL6_WITH_MUJOCO OFF)
if(NOT CMAKE_CROSSCOMPILING)
  find_package(mujoco 2.2 QUIET)
  if(mujoco_FOUND)
    set(CRAWL6_WITH_MUJOCO ON)
  else()
    message(WARNING "libmujoco-dev not found: host simulation and MuJoCo tests are not built (run `make deps`)")
  endif()
endif()

# Open MPI (campaigns and design sweeps, host only) and NLopt (geometry co-design): host tools
# only; the tools that need them are not built when they are missing (run `make deps`).
set(CRAWL6_WITH_MPI OFF)
set(CRAWL6_WITH_NLOPT OFF)
if(NOT CMAKE_CROSSCOMPILING AND NOT CRAWL6_FUZZ)
  find_package(MPI QUIET COMPONENTS C)
  if(MPI_C_FOUND)
    set(CRAWL6_WITH_MPI ON)
    find_program(CRAWL6_MPIEXEC NAMES mpirun mpiexec)
  else()
    message(WARNING "Open MPI not found: crawl6-campaign and crawl6-design are not built (run `make deps`)")
  endif()
  find_package(NLopt QUIET)
  if(NLopt_FOUND)
    set(CRAWL6_WITH_NLOPT ON)
  else()
    message(WARNING "NLopt not found: crawl6-design is not built (run `make deps`)")
  endif()
endif()

add_library(crawl6_eigen INTERFACE)
target_include_directories(crawl6_eigen SYSTEM INTERFACE ${EIGEN3_INCLUDE_DIR})
add_library(crawl6_json INTERFACE)
target_include_directories(crawl6_json SYSTEM INTERFACE ${NLOHMANN_JSON_INCLUDE_DIR})
add_library(crawl6_cli11 INTERFACE)
target_include_directories(crawl6_cli11 SYSTEM INTERFACE ${CLI11_INCLUDE_DIR})

enable_testing()

# crawl6_add_test(NAME SOURCES a.cpp ... [LIBS l ...] [WRAP sym ...] [HOST_ONLY] [RUN_WITH cmd ...])
# A CMocka test executable registered with CTest. When cross compiling, CTest runs it
# through CMAKE_CROSSCOMPILING_EMULATOR (qemu-arm, see toolchain.cmake).
# WRAP adds -Wl,--wrap=sym so the test can define __wrap_sym mocks.
# RUN_WITH runs the test through a wrapper command (e.g. xvfb-run -a for a display).
function(crawl6_add_test name)
  cmake_parse_arguments(T "HOST_ONLY" "" "SOURCES;LIBS;WRAP;LABELS;RUN_WITH" ${ARGN})
  if(T_HOST_ONLY AND CMAKE_CROSSCOMPILING)
    return()
  endif()
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} SYSTEM PRIVATE ${CMOCKA_INCLUDE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} ${CMOCKA_LIBRARY})
  foreach(sym IN LISTS T_WRAP)
    target_link_options(${name} PRIVATE "-Wl,--wrap=${sym}")
  endforeach()
  if(T_RUN_WITH)
    add_test(NAME ${name} COMMAND ${T_RUN_WITH} $<TARGET_FILE:${name}>)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT 300
                       ENVIRONMENT "CRAWL6_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

add_subdirectory(units)
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(gait)
add_subdirectory(tables)
add_subdirectory(host_sim)
add_subdirectory(tools)
add_subdirectory(tests)
if(CRAWL6_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
