# units: header-only angle constants and conversions (units.h); no dependencies, so every layer links it.
add_library(crawl6_units INTERFACE)
target_include_directories(crawl6_units INTERFACE ${PROJECT_SOURCE_DIR})
