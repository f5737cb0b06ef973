# Tests of tools/tablegen/ and of the generated tables it writes into tables/generated/.
if(TARGET crawl6_tables_builtin)
  crawl6_add_test(test_builtin_tables SOURCES test_builtin_tables.cpp LIBS crawl6_tables_builtin)
endif()
if(TARGET crawl6_tablegen AND TARGET crawl6_tables_builtin)
  crawl6_add_test(test_tablegen SOURCES test_tablegen.cpp LIBS crawl6_tablegen crawl6_tables_builtin crawl6_json HOST_ONLY)
  # Plans spin_clockwise's routes and two crabs' switches from scratch and replays every committed
  # route and switch: 40 s optimised, over the 300 s limit in the Debug ASan build (Eigen at -O0:
  # its first case alone ran over a minute), like the regeneration below.
  crawl6_add_test(test_routes_timed SOURCES test_routes_timed.cpp LIBS crawl6_tablegen crawl6_tables_builtin HOST_ONLY
                  LABELS no-asan)
  add_test(NAME test_tablegen_regenerate COMMAND test_tablegen regenerate)
  set_tests_properties(test_tablegen_regenerate PROPERTIES LABELS no-asan TIMEOUT 300
                       ENVIRONMENT "CRAWL6_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
if(TARGET crawl6_tablegen_calibration AND TARGET crawl6_tables_builtin)
  crawl6_add_test(test_tablegen_calibration SOURCES test_tablegen_calibration.cpp
    LIBS crawl6_tablegen_calibration crawl6_tables_builtin HOST_ONLY LABELS no-asan)
endif()
