# Install layout of the armhf Debian package (tools/deb/build-deb.sh stages it with cmake --install).
if(TARGET crawl6d)
  install(TARGETS crawl6d RUNTIME DESTINATION sbin)
endif()
if(TARGET crawl6ctl)
  install(TARGETS crawl6ctl RUNTIME DESTINATION bin)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/firmware/crawl6.service)
  # Debian 12 keeps units under /lib/systemd/system.
  install(FILES ${PROJECT_SOURCE_DIR}/firmware/crawl6.service DESTINATION /lib/systemd/system)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/firmware/etc/crawl6d.toml)
  install(FILES ${PROJECT_SOURCE_DIR}/firmware/etc/crawl6d.toml DESTINATION /etc/crawl6)
endif()
# The packaged programs link with full RELRO (Debian hardening, lintian hardening-no-bindnow): the
# dynamic linker resolves every symbol at start, so no lazy binding runs inside the 50 Hz loop and
# the GOT is read-only afterwards.
foreach(program crawl6d crawl6ctl)
  if(TARGET ${program})
    target_link_options(${program} PRIVATE -Wl,-z,relro,-z,now)
  endif()
endforeach()
