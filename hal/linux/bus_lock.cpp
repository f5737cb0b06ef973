// flock(LOCK_EX) on the i2c-dev node itself: no extra lock file to get wrong or leave behind.
#include "hal/linux/bus_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>

namespace crawl6::hal {

BusLock BusLock::acquire(const std::string& device) {
  const int fd = ::open(device.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return BusLock(-1, Result::open_failed, errno);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd);
    return BusLock(-1, e == EWOULDBLOCK ? Result::busy : Result::lock_failed, e);
  }
  return BusLock(fd, Result::held, 0);
}

BusLock::BusLock(BusLock&& other) noexcept : fd_(other.fd_), result_(other.result_), errno_(other.errno_) {
  other.fd_ = -1;
}

BusLock& BusLock::operator=(BusLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    result_ = other.result_;
    errno_ = other.errno_;
    other.fd_ = -1;
  }
  return *this;
}

BusLock::~BusLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace crawl6::hal
