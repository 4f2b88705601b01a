#pragma once
// In-process CAN bus for unit tests: every endpoint attached to one Hub sees the frames sent by
// the others (not its own, like SocketCAN without CAN_RAW_RECV_OWN_MSGS). Thread-safe; not for
// the real-time path (it locks and allocates).
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "panohead/can/can_bus.hpp"

namespace panohead::can {

class InProcessBus;

class Hub : public std::enable_shared_from_this<Hub> {
 public:
  static std::shared_ptr<Hub> create(std::size_t queue_capacity = 4096);
  std::unique_ptr<InProcessBus> connect(std::string name);
  // Delivers an error frame to every endpoint (as a controller reporting bus errors would).
  void inject_error(std::uint32_t error_class);
  // Takes the bus down / up: sends fail with bus_down while down.
  void set_down(bool down);

 private:
  friend class InProcessBus;
  explicit Hub(std::size_t capacity) : capacity_(capacity) {}
  void deliver(const InProcessBus* from, const Frame& f);
  void detach(InProcessBus* bus);
  std::mutex mutex_;
  std::vector<InProcessBus*> endpoints_;
  std::size_t capacity_;
  bool down_ = false;
};

class InProcessBus final : public Bus {
 public:
  ~InProcessBus() override;
  Status send(const Frame& frame) override;
  Status receive(Frame& out, std::chrono::microseconds timeout) override;
  Status set_filters(std::span<const Filter> filters) override;
  std::string_view name() const override { return name_; }
  int last_errno() const override { return 0; }

 private:
  friend class Hub;
  InProcessBus(std::shared_ptr<Hub> hub, std::string name) : hub_(std::move(hub)), name_(std::move(name)) {}
  bool accepts(const Frame& f) const;  // called with hub mutex held
  std::shared_ptr<Hub> hub_;
  std::string name_;
  std::deque<Frame> queue_;
  std::vector<Filter> filters_;
  std::condition_variable cv_;
};

}  // namespace panohead::can
