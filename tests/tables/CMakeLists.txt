# Tests of tables/: the compiled-in gait table format (validation) and its playback interpolation,
# on the firmware core's hand-made fixtures (tests/firmware/core_fixture.h).
crawl6_add_test(test_gait_table SOURCES test_gait_table.cpp LIBS crawl6_firmware_core crawl6_hal_sim)
crawl6_add_test(test_interpolate SOURCES test_interpolate.cpp LIBS crawl6_tables)
