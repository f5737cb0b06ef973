# tables: the compiled-in gait table format, its playback interpolation, and the table sets.
add_library(crawl6_tables STATIC gait_table.cpp interpolate.cpp)
target_include_directories(crawl6_tables PUBLIC ${PROJECT_SOURCE_DIR})

# The set crawl6d, crawl6-sim and bench_sim link when there are no generated tables: the home
# pose and no gaits (defines crawl6::tables::builtin_table_set() of builtin_tables.h).
add_library(crawl6d_stand_only_tables STATIC stand_only_tables.cpp)
target_link_libraries(crawl6d_stand_only_tables PUBLIC crawl6_tables)

# The generated gait tables (tools/tablegen: crawl6-tablegen generate), linked by crawl6d and
# crawl6-sim instead of the stand-only set when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/generated/builtin_tables.cpp)
  add_library(crawl6_tables_builtin STATIC generated/builtin_tables.cpp)
  target_link_libraries(crawl6_tables_builtin PUBLIC crawl6_tables)
endif()
