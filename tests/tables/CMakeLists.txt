# Tests of tables/: the compiled-in gait table format (validation), on the firmware core's fixtures.
crawl6_add_test(test_gait_table SOURCES test_gait_table.cpp LIBS crawl6_firmware_core crawl6_hal_sim)
