#include "panohead/can/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace panohead::can {
namespace {

Status classify(int e) {
  switch (e) {
    case EAGAIN: case ENOBUFS: return Status::would_block;
    case ENETDOWN: case ENODEV: case ENXIO: case ENETUNREACH: return Status::bus_down;
    case EINVAL: return Status::invalid;
    default: return Status::error;
  }
}

std::int64_t now_realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

SocketCanBus::SocketCanBus(const std::string& interface_name, bool receive_own_frames) : name_(interface_name) {
  if (interface_name.empty() || interface_name.size() >= IFNAMSIZ) {
    throw OpenError("CAN interface name '" + interface_name + "' is invalid (1.." + std::to_string(IFNAMSIZ - 1) + " characters)");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    throw OpenError("CAN interface '" + interface_name + "': cannot open a SocketCAN socket: " + std::strerror(e) +
                    (e == EAFNOSUPPORT ? " (this kernel has no CAN support; use ci/vcan-run)" : ""));
  }
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw OpenError("CAN interface '" + interface_name + "': " + what + (e ? std::string(": ") + std::strerror(e) : ""));
  };
  const unsigned index = if_nametoindex(interface_name.c_str());
  if (index == 0) {
    errno = 0;
    fail("no such network interface (create it, e.g. 'ip link add dev " + interface_name + " type vcan')");
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_name.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) fail("cannot read interface flags");
  if (!(ifr.ifr_flags & IFF_UP)) {
    errno = 0;
    fail("interface is down (ip link set " + interface_name + " up)");
  }
  const can_err_mask_t err_mask = CAN_ERR_MASK;  // deliver every error class: faults are never silent
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) fail("cannot enable error frames");
  const int own = receive_own_frames ? 1 : 0;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) fail("cannot set own-frame reception");
  // Prefer hardware receive stamps; fall back to kernel software stamps (vcan has only those).
  const int stamping = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE | SOF_TIMESTAMPING_RX_SOFTWARE |
                       SOF_TIMESTAMPING_SOFTWARE;
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPING, &stamping, sizeof stamping) < 0) fail("cannot enable receive timestamps");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) fail("cannot bind");
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

Status SocketCanBus::send(const Frame& f) {
  if (!valid(f)) return Status::invalid;
  can_frame cf{};
  cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u) | (f.rtr ? CAN_RTR_FLAG : 0u);
  cf.len = f.dlc;
  std::memcpy(cf.data, f.data.data(), f.dlc);
  const ssize_t n = ::write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    errno_ = 0;
    return Status::ok;
  }
  errno_ = n < 0 ? errno : EIO;
  return classify(errno_);
}

Status SocketCanBus::receive(Frame& out, std::chrono::microseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) char control[256];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN) {
        errno_ = errno;
        return classify(errno_);
      }
      // Nothing queued: wait for readability until the deadline (robust to spurious wake-ups).
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return Status::timeout;
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>((left.count() + 999) / 1000));
      if (r < 0 && errno != EINTR) {
        errno_ = errno;
        return Status::error;
      }
      if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
        errno_ = ENETDOWN;
        return Status::bus_down;
      }
      continue;
    }
    if (n != static_cast<ssize_t>(sizeof cf)) {
      errno_ = EIO;
      return Status::error;
    }
    out.error = (cf.can_id & CAN_ERR_FLAG) != 0;
    out.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    out.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
    out.id = cf.can_id & (out.error ? CAN_ERR_MASK : (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK));
    out.dlc = cf.len > 8 ? 8 : cf.len;
    std::memcpy(out.data.data(), cf.data, 8);
    out.stamp_source = Frame::StampSource::user;
    out.stamp_ns = now_realtime_ns();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPING) {
        timespec ts[3];
        std::memcpy(ts, CMSG_DATA(c), sizeof ts);
        if (ts[2].tv_sec || ts[2].tv_nsec) {
          out.stamp_ns = static_cast<std::int64_t>(ts[2].tv_sec) * 1'000'000'000 + ts[2].tv_nsec;
          out.stamp_source = Frame::StampSource::hardware;
        } else if (ts[0].tv_sec || ts[0].tv_nsec) {
          out.stamp_ns = static_cast<std::int64_t>(ts[0].tv_sec) * 1'000'000'000 + ts[0].tv_nsec;
          out.stamp_source = Frame::StampSource::kernel;
        }
      }
    }
    errno_ = 0;
    return Status::ok;
  }
}

Status SocketCanBus::set_filters(std::span<const Filter> filters) {
  can_filter raw[64];
  if (filters.size() > 64) {
    errno_ = EINVAL;
    return Status::invalid;
  }
  for (std::size_t i = 0; i < filters.size(); ++i) {
    const auto& f = filters[i];
    raw[i].can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u);
    raw[i].can_mask = f.mask | CAN_EFF_FLAG | CAN_RTR_FLAG;  // match frame format too
    if (!f.extended) raw[i].can_mask &= ~CAN_RTR_FLAG;
  }
  // An empty list accepts everything (SocketCAN's default filter is id 0 / mask 0).
  can_filter accept_all{0, 0};
  const void* data = filters.empty() ? static_cast<const void*>(&accept_all) : static_cast<const void*>(raw);
  const socklen_t len = static_cast<socklen_t>((filters.empty() ? 1 : filters.size()) * sizeof(can_filter));
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, data, len) < 0) {
    errno_ = errno;
    return Status::error;
  }
  errno_ = 0;
  return Status::ok;
}

}  // namespace panohead::can
