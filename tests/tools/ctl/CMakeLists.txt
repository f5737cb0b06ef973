# Tests of tools/: crawl6ctl's client, key parser, subcommands, direct mode (on the simulated
# PCA9685), the calibration guide's commands and, when crawl6d exists, end to end against
# `crawl6d --hal sim`.
if(NOT TARGET crawl6_ctl)
  return()
endif()
crawl6_add_test(test_ctl_client SOURCES test_ctl_client.cpp LIBS crawl6_ctl)
crawl6_add_test(test_ctl_keys SOURCES test_ctl_keys.cpp LIBS crawl6_ctl)
crawl6_add_test(test_ctl_drive SOURCES test_ctl_drive.cpp LIBS crawl6_ctl crawl6_json)
crawl6_add_test(test_ctl_cli SOURCES test_ctl_cli.cpp LIBS crawl6_ctl)
crawl6_add_test(test_ctl_direct SOURCES test_ctl_direct.cpp LIBS crawl6_ctl crawl6_hal_sim)
crawl6_add_test(test_ctl_exchange SOURCES test_ctl_exchange.cpp LIBS crawl6_ctl)
crawl6_add_test(test_ctl_app SOURCES test_ctl_app.cpp LIBS crawl6_ctl)
crawl6_add_test(test_ctl_docs SOURCES test_ctl_docs.cpp LIBS crawl6_ctl crawl6_hal_sim)

# End to end against the real daemon (host only), in its own file.
include(${CMAKE_CURRENT_SOURCE_DIR}/e2e.cmake OPTIONAL)
