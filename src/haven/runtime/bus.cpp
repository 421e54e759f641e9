#include "haven/runtime/bus.hpp"

namespace haven::runtime {

std::size_t Bus::dispatch(std::size_t max_messages) {
  std::size_t delivered = 0;
  while (!queue_.empty() && delivered < max_messages) {
    Envelope e = std::move(queue_.front());
    queue_.pop_front();
    for (const auto& t : taps_) t(e);
    if (auto it = handlers_.find(std::type_index(e.payload.type())); it != handlers_.end()) {
      for (const auto& h : it->second) h(e);
    }
    ++delivered;
  }
  return delivered;
}

}  // namespace haven::runtime
