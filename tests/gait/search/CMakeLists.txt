# Tests of gait/search.
foreach(t grid table sample config_eval stance path spin arc)
  crawl6_add_test(test_search_${t} SOURCES test_search_${t}.cpp LIBS crawl6_gait_search)
endforeach()
crawl6_add_test(test_search_threads SOURCES test_search_threads.cpp LIBS crawl6_gait_search)
crawl6_add_test(test_robustness SOURCES test_robustness.cpp LIBS crawl6_gait_search)
