#include "panohead/can/inprocess_bus.hpp"

#include <algorithm>

namespace panohead::can {
namespace {
std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

std::shared_ptr<Hub> Hub::create(std::size_t queue_capacity) {
  return std::shared_ptr<Hub>(new Hub(queue_capacity));
}

std::unique_ptr<InProcessBus> Hub::connect(std::string name) {
  std::unique_ptr<InProcessBus> bus(new InProcessBus(shared_from_this(), std::move(name)));
  std::lock_guard lock(mutex_);
  endpoints_.push_back(bus.get());
  return bus;
}

void Hub::detach(InProcessBus* bus) {
  std::lock_guard lock(mutex_);
  endpoints_.erase(std::remove(endpoints_.begin(), endpoints_.end(), bus), endpoints_.end());
}

void Hub::deliver(const InProcessBus* from, const Frame& f) {
  // Caller holds mutex_.
  Frame stamped = f;
  stamped.stamp_ns = steady_ns();
  stamped.stamp_source = Frame::StampSource::user;
  for (InProcessBus* ep : endpoints_) {
    if (ep == from || !ep->accepts(stamped)) continue;
    if (ep->queue_.size() >= capacity_) ep->queue_.pop_front();  // receive buffer overrun drops the oldest, like a socket
    ep->queue_.push_back(stamped);
    ep->cv_.notify_one();
  }
}

void Hub::inject_error(std::uint32_t error_class) {
  std::lock_guard lock(mutex_);
  Frame e;
  e.error = true;
  e.id = error_class;
  e.dlc = 8;
  deliver(nullptr, e);
}

void Hub::set_down(bool down) {
  std::lock_guard lock(mutex_);
  down_ = down;
}

InProcessBus::~InProcessBus() { hub_->detach(this); }

bool InProcessBus::accepts(const Frame& f) const {
  if (f.error || filters_.empty()) return true;
  return std::any_of(filters_.begin(), filters_.end(), [&](const Filter& flt) {
    return flt.extended == f.extended && (f.id & flt.mask) == (flt.id & flt.mask);
  });
}

Status InProcessBus::send(const Frame& frame) {
  if (!valid(frame)) return Status::invalid;
  std::lock_guard lock(hub_->mutex_);
  if (hub_->down_) return Status::bus_down;
  hub_->deliver(this, frame);
  return Status::ok;
}

Status InProcessBus::receive(Frame& out, std::chrono::microseconds timeout) {
  std::unique_lock lock(hub_->mutex_);
  if (!cv_.wait_for(lock, timeout, [&] { return !queue_.empty(); })) return Status::timeout;
  out = queue_.front();
  queue_.pop_front();
  return Status::ok;
}

Status InProcessBus::set_filters(std::span<const Filter> filters) {
  std::lock_guard lock(hub_->mutex_);
  filters_.assign(filters.begin(), filters.end());
  return Status::ok;
}

}  // namespace panohead::can
