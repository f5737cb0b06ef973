# Linux backends of the HAL: i2c-dev, libgpiod v1.6, CLOCK_MONOTONIC. The only folder that
# includes <linux/i2c-dev.h>, <linux/i2c.h> or <gpiod.h>.
add_library(crawl6_hal_linux STATIC
  linux_error.cpp
  linux_i2c_bus.cpp
  linux_gpio.cpp
  linux_clock.cpp
  bus_lock.cpp)
target_link_libraries(crawl6_hal_linux PUBLIC crawl6_hal_core ${GPIOD_LIBRARY})
target_include_directories(crawl6_hal_linux SYSTEM PRIVATE ${GPIOD_INCLUDE_DIR})
