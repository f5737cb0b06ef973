// Exclusive flock on an i2c-dev node, so crawl6d and crawl6ctl --direct never drive the
// PCA9685 under each other. The kernel drops the lock when the holder dies.
#pragma once

#include <string>

namespace crawl6::hal {

class BusLock {
 public:
  enum class Result { held, open_failed, busy, lock_failed };

  // Opens `device` read-only (no other access is needed for flock) and takes LOCK_EX without
  // blocking. On failure nothing stays open; result() and error_number() (errno) say why.
  static BusLock acquire(const std::string& device);

  BusLock(BusLock&& other) noexcept;
  BusLock& operator=(BusLock&& other) noexcept;
  BusLock(const BusLock&) = delete;
  BusLock& operator=(const BusLock&) = delete;
  ~BusLock();

  Result result() const { return result_; }
  bool held() const { return result_ == Result::held; }
  int error_number() const { return errno_; }

 private:
  BusLock(int fd, Result result, int error_number) : fd_(fd), result_(result), errno_(error_number) {}
  int fd_ = -1;
  Result result_ = Result::open_failed;
  int errno_ = 0;
};

}  // namespace crawl6::hal
