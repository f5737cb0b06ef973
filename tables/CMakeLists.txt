# tables: the compiled-in gait table format and the generated tables themselves.
add_library(crawl6_tables STATIC gait_table.cpp)
target_include_directories(crawl6_tables PUBLIC ${PROJECT_SOURCE_DIR})

# The generated gait tables (tools/tablegen: crawl6-tablegen generate), linked by crawl6d and
# crawl6-sim instead of the stand-only set when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/generated/builtin_tables.cpp)
  add_library(crawl6_tables_builtin STATIC generated/builtin_tables.cpp)
  target_link_libraries(crawl6_tables_builtin PUBLIC crawl6_tables)
endif()
