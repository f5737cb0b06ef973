# Cross toolchain for the BeagleBone Black: Debian armhf, AM335x Cortex-A8, hard float, NEON.
set(CRAWL6_TRIPLE arm-linux-gnueabihf)

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR armv7l)

find_program(CRAWL6_CROSS_CC ${CRAWL6_TRIPLE}-gcc)
find_program(CRAWL6_CROSS_CXX ${CRAWL6_TRIPLE}-g++)
if(NOT CRAWL6_CROSS_CC OR NOT CRAWL6_CROSS_CXX)
  message(FATAL_ERROR "${CRAWL6_TRIPLE}-gcc/g++ not found: install crossbuild-essential-armhf (make deps)")
endif()
set(CMAKE_C_COMPILER ${CRAWL6_CROSS_CC})
set(CMAKE_CXX_COMPILER ${CRAWL6_CROSS_CXX})

# -Wno-psabi: GCC notes that the ARM ABI for passing some structs changed in GCC 7.1; everything
# here is built by one compiler, so the note is noise.
set(CRAWL6_CPU_FLAGS "-mcpu=cortex-a8 -mfpu=neon -mfloat-abi=hard -mthumb -Wno-psabi")
# Debian's own hardening flags (dpkg-buildflags): the robot's binaries are what the package ships,
# and lintian checks for fortified libc calls.
set(CRAWL6_HARDENING_FLAGS "-D_FORTIFY_SOURCE=2 -fstack-protector-strong -Wformat -Werror=format-security")
set(CMAKE_C_FLAGS_INIT "${CRAWL6_CPU_FLAGS} ${CRAWL6_HARDENING_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${CRAWL6_CPU_FLAGS} ${CRAWL6_HARDENING_FLAGS}")

# Debian multiarch: armhf libraries live in /usr/lib/arm-linux-gnueabihf, headers in /usr/include.
set(CMAKE_LIBRARY_ARCHITECTURE ${CRAWL6_TRIPLE})
set(CMAKE_FIND_ROOT_PATH /usr/${CRAWL6_TRIPLE} /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Unit tests of the cross build run under user-mode qemu on the multiarch libc6:armhf, the same
# Debian packages the BeagleBone runs: `-L /` (no path remapping), so the program interpreter
# /lib/ld-linux-armhf.so.3 and libc.so.6 both come from /lib/arm-linux-gnueabihf.
# Not `-L /usr/arm-linux-gnueabihf`: that prefix holds the cross libc (libc6-armhf-cross
# 2.36-8), but it has no lib/arm-linux-gnueabihf, so qemu loads that prefix's ld.so (2.36-8) while
# ld.so's search falls through to the host's /lib/arm-linux-gnueabihf/libc.so.6 (libc6:armhf
# 2.36-9+deb12u15). The two disagree on ld.so's private data (readelf -Ws: _rtld_global is 2352
# bytes in the cross ld.so, 2360 in the multiarch one), and libc reads it in pthread_create and in
# the child after fork(): both died with SIGSEGV (even a 5-line program); -E LD_DEBUG=libs shows
# the mixed pair, and forcing the matched cross pair (-E LD_LIBRARY_PATH=/lib) made them work too.
find_program(CRAWL6_QEMU_ARM qemu-arm)
if(NOT CRAWL6_QEMU_ARM)
  message(FATAL_ERROR "qemu-arm not found: install qemu-user (make deps)")
endif()
if(NOT EXISTS /lib/ld-linux-armhf.so.3 OR NOT EXISTS /lib/${CRAWL6_TRIPLE}/libc.so.6)
  message(FATAL_ERROR "the armhf C library (libc6:armhf, /lib/ld-linux-armhf.so.3) is missing: "
                      "qemu-arm runs the armhf tests on it (make deps)")
endif()
set(CMAKE_CROSSCOMPILING_EMULATOR ${CRAWL6_QEMU_ARM} -L /)
