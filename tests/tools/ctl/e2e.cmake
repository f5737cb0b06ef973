# End to end against the real daemon, once crawl6d exists (host only: it runs the host binary).
if(TARGET crawl6_ctl AND TARGET crawl6d)
  crawl6_add_test(test_ctl_e2e SOURCES test_ctl_e2e.cpp LIBS crawl6_ctl crawl6_json HOST_ONLY)
  if(TARGET test_ctl_e2e)
    target_compile_definitions(test_ctl_e2e PRIVATE CRAWL6D_PATH="$<TARGET_FILE:crawl6d>")
    add_dependencies(test_ctl_e2e crawl6d)
  endif()
endif()
