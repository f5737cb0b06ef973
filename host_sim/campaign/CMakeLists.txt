# crawl6-campaign: Monte-Carlo robustness campaign on the host simulation (Open MPI). The engine
# (crawl6_campaign: perturbation files, runs, checkpoint, summary) has no MPI; only the tool does.
add_library(crawl6_campaign STATIC perturbation.cpp campaign.cpp)
target_include_directories(crawl6_campaign SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
target_link_libraries(crawl6_campaign PUBLIC crawl6_host_sim)
if(NOT CRAWL6_WITH_MPI OR NOT TARGET crawl6_tables_builtin)
  message(STATUS "crawl6-campaign: needs Open MPI and generated gait tables; not built")
  return()
endif()
add_executable(crawl6-campaign campaign_main.cpp)
target_link_libraries(crawl6-campaign PRIVATE crawl6_campaign crawl6_cli11 crawl6_tables_builtin
                      MPI::MPI_C)
# The C API from C++: without this mpi.h pulls in the deprecated C++ bindings (not linked).
target_compile_definitions(crawl6-campaign PRIVATE CRAWL6_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}" OMPI_SKIP_MPICXX=1
                          MPICH_SKIP_MPICXX=1)
