#pragma once
// The kernel's PM QoS CPU-latency request for the real-time loops (lvi_controller in real time by
// default, --no-cpu-latency-request: off; lvi_plant --cpu-latency-us; tools/launch.sh passes both
// in real time): what cyclictest does while it measures the floor (rt-tests' set_latency_target;
// the kernel's Documentation/power/pm_qos_interface.rst).
//   CpuLatencyRequest  opens /dev/cpu_dma_latency read-write, writes the request as a native
//                      int32 in us (0: no idle state with any exit latency) and keeps the fd open
//                      until it is destroyed: the kernel honours the request while any process
//                      holds its fd, and drops it when the fd is closed (also when the process
//                      dies). Idle CPUs then stay in idle states no deeper than the request
//                      (haltpoll, this project's VMs: they poll instead of halting the vCPU), so
//                      a loop's wake-up does not pay the exit from a deep one. The trade-off: an
//                      idle CPU polls (power, heat; a busy vCPU on a VM) for as long as it is held.
//                      Without the file or the permission (root: the device is mode 0600) nothing
//                      is held: held() false, error() the errno; the caller warns in one line and
//                      runs without it (summary key "cpu_latency_request_us" -1).
//   ReadCpuLatencyUs   the kernel's effective request (the least of every holder's), us, as a
//                      read of the device returns it; -1 when it cannot be read.
// Start-up only (open, write, close are system calls): never in the per-tick path; allocates
// nothing.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string>

namespace lvi::loop {

inline constexpr const char* kCpuLatencyDevice = "/dev/cpu_dma_latency";
// The flags' range, us: 0 (the default, cyclictest's) to 1 s (the kernel takes any int32 >= 0;
// longer ones are no request at all on any machine this runs on).
inline constexpr int32_t kCpuLatencyMaxUs = 1000000;

class CpuLatencyRequest {
 public:
  // us in [0, kCpuLatencyMaxUs] (the flag parsers reject the rest; here anything else is not
  // written: held() false, error() EINVAL). path: the device (another file in tests).
  explicit CpuLatencyRequest(int32_t us, const char* path = kCpuLatencyDevice) : requested_us_(us), path_(path) {
    if (us < 0 || us > kCpuLatencyMaxUs) {
      error_ = EINVAL;
      return;
    }
    fd_ = ::open(path, O_RDWR | O_CLOEXEC);
    if (fd_ < 0) {
      error_ = errno;
      return;
    }
    if (::write(fd_, &us, sizeof us) != static_cast<ssize_t>(sizeof us)) {
      error_ = errno != 0 ? errno : EIO;
      Release();
      return;
    }
  }
  ~CpuLatencyRequest() { Release(); }
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;

  bool held() const { return fd_ >= 0; }
  int32_t us() const { return held() ? requested_us_ : -1; }  // the request held, us; -1 when none
  int error() const { return error_; }               // errno of the failed open or write; 0 when held
  // The one-line warning for a request not held (the caller prints it): "PROGRAM: warning: ...".
  std::string RefusedWarning(const std::string& program) const {
    return program + ": warning: cannot hold a CPU-latency request of " + std::to_string(requested_us_) + " us on " +
           path_ + " (" + std::strerror(error_) + "); idle CPUs may enter deep idle states";
  }

 private:
  void Release() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int32_t requested_us_;
  const char* path_;
  int fd_ = -1;
  int error_ = 0;
};

inline int32_t ReadCpuLatencyUs(const char* path = kCpuLatencyDevice) {
  const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  int32_t v = -1;
  const bool ok = ::read(fd, &v, sizeof v) == static_cast<ssize_t>(sizeof v);
  ::close(fd);
  return ok ? v : -1;
}

}  // namespace lvi::loop
