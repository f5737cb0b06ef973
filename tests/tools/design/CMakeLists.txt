# Tests of tools/design (crawl6-design): geometry invariants, bounds-file errors, and the command
# line's determinism across rank counts and over stop/resume.
# no-asan: their grid evaluations take over 5 min in the unoptimised ASan build (40 s on the host).
crawl6_add_test(test_design SOURCES test_design.cpp LIBS crawl6_design crawl6_gait HOST_ONLY LABELS no-asan)
add_executable(test_design_cli test_design_cli.cpp)
target_include_directories(test_design_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(test_design_cli SYSTEM PRIVATE ${CMOCKA_INCLUDE_DIR})
target_link_libraries(test_design_cli PRIVATE ${CMOCKA_LIBRARY})
add_test(NAME test_design_cli COMMAND test_design_cli $<TARGET_FILE:crawl6-design>)
add_test(NAME test_design_cli_mpi COMMAND test_design_cli $<TARGET_FILE:crawl6-design> mpi "${CRAWL6_MPIEXEC}")
set_tests_properties(test_design_cli test_design_cli_mpi PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS no-asan
                     ENVIRONMENT "CRAWL6_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
