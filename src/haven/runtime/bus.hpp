#pragma once
// Typed publish–subscribe. A message type T names its topic with `static constexpr const char*
// kTopic`. Delivery is deferred to dispatch(), in publication order, so that what an app
// publishes while handling a message is seen after everything already queued — the order is a
// function of the inputs only. Subscribers must outlive the bus.
#include <any>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <typeindex>
#include <unordered_map>
#include <vector>

namespace haven::runtime {

struct Envelope {
  std::uint64_t sequence = 0;
  double t_s = 0;  // the bus time when it was published
  std::string topic;
  std::any payload;  // a T
};

class Bus {
 public:
  template <typename T>
  void subscribe(std::function<void(const T&, double t_s)> handler) {
    handlers_[std::type_index(typeid(T))].push_back([h = std::move(handler)](const Envelope& e) {
      h(std::any_cast<const T&>(e.payload), e.t_s);
    });
  }

  template <typename T>
  void publish(T message) {
    queue_.push_back(Envelope{next_sequence_++, now_s_, T::kTopic, std::any(std::move(message))});
  }

  // Sees every message at delivery, before the subscribers.
  void tap(std::function<void(const Envelope&)> observer) { taps_.push_back(std::move(observer)); }

  void set_time(double t_s) { now_s_ = t_s; }
  double time_s() const { return now_s_; }

  // Delivers until the queue is empty (including messages published by handlers); returns how
  // many were delivered. `max_messages` bounds a feedback loop between apps.
  std::size_t dispatch(std::size_t max_messages = 100000);

  std::size_t pending() const { return queue_.size(); }

 private:
  std::unordered_map<std::type_index, std::vector<std::function<void(const Envelope&)>>> handlers_;
  std::vector<std::function<void(const Envelope&)>> taps_;
  std::deque<Envelope> queue_;
  std::uint64_t next_sequence_ = 0;
  double now_s_ = 0;
};

}  // namespace haven::runtime
