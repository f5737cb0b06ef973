# crawl6-design: geometry co-design (host only; needs NLopt and Open MPI).
if(CMAKE_CROSSCOMPILING OR NOT CRAWL6_WITH_NLOPT OR NOT CRAWL6_WITH_MPI)
  return()
endif()
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)
# The pieces apart from main, so the tests drive them in process without MPI.
add_library(crawl6_design STATIC geometry.cpp settings.cpp evaluate.cpp journal.cpp optimize.cpp)
target_include_directories(crawl6_design PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(crawl6_design SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
target_link_libraries(crawl6_design PUBLIC crawl6_gait_search crawl6_json crawl6_eigen PRIVATE crawl6_gait_progress NLopt::nlopt)
add_executable(crawl6-design crawl6_design.cpp)
target_link_libraries(crawl6-design PRIVATE crawl6_design crawl6_cli11 MPI::MPI_C)
# The C API only (Open MPI's mpi.h pulls in the C++ bindings otherwise, which MPI::MPI_C does not link).
target_compile_definitions(crawl6-design PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
