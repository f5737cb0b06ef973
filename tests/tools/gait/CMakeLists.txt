# Tests of tools/gait (crawl6-gait's own pieces; the search itself is tested in tests/gait/search).
crawl6_add_test(test_gait_progress SOURCES test_progress.cpp LIBS crawl6_gait_progress)
