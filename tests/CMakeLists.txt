# Tests mirror the source tree: tests/hal/... tests hal/..., and so on.
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(tables)
add_subdirectory(gait)
add_subdirectory(bench)

# The cross build must produce ARM hard-float ELF files, not host ones that happen to link.
if(CMAKE_CROSSCOMPILING)
  add_test(NAME cross_build_emits_arm_hardfloat_elf
           COMMAND sh -c "file -b \"$1\" | grep -q 'ELF 32-bit LSB.*ARM, EABI5' && readelf -A \"$1\" | grep -q 'Tag_ABI_VFP_args: VFP registers'"
                   sh $<TARGET_FILE:test_pca9685>)
endif()

# The armhf Debian package (make deb): needs both binaries of the cross build.
if(CMAKE_CROSSCOMPILING AND TARGET crawl6d AND TARGET crawl6ctl)
  add_test(NAME deb_package_installs_into_a_throwaway_root
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/test_deb.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  # make deploy against fake ssh/scp and a throwaway root (tests/packaging/test_deploy.sh).
  add_test(NAME deb_deploy_installs_over_fake_ssh_and_stops_on_each_failure
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/test_deploy.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  # Both run `make deb`, whose cross step runs ninja in this build directory: one at a time.
  set_tests_properties(deb_package_installs_into_a_throwaway_root
                       deb_deploy_installs_over_fake_ssh_and_stops_on_each_failure
                       PROPERTIES RESOURCE_LOCK crawl6_armhf_build_dir)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/ctl/CMakeLists.txt)
  add_subdirectory(tools/ctl)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/host_sim/CMakeLists.txt)
  add_subdirectory(host_sim)
endif()
# crawl6-gait's progress line (tools/gait).
if(TARGET crawl6_gait_progress)
  add_subdirectory(tools/gait)
endif()
# The gait table generator and the tables it wrote (tools/tablegen, tables/generated).
add_subdirectory(tools/tablegen)
# crawl6-design (tools/design; built only with NLopt and Open MPI).
if(TARGET crawl6-design)
  add_subdirectory(tools/design)
endif()
