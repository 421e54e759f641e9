#include "haven/runtime/bus.hpp"

#include <gtest/gtest.h>

namespace haven::runtime {
namespace {

struct Ping {
  static constexpr const char* kTopic = "ping";
  int n = 0;
};
struct Pong {
  static constexpr const char* kTopic = "pong";
  int n = 0;
};

TEST(Bus, DeliversInPublicationOrderIncludingMessagesPublishedByHandlers) {
  Bus bus;
  std::vector<std::string> seen;
  bus.subscribe<Ping>([&](const Ping& p, double) {
    seen.push_back("ping" + std::to_string(p.n));
    if (p.n < 2) bus.publish(Pong{p.n});
  });
  bus.subscribe<Pong>([&](const Pong& p, double) { seen.push_back("pong" + std::to_string(p.n)); });
  bus.publish(Ping{0});
  bus.publish(Ping{1});
  bus.publish(Ping{2});
  EXPECT_EQ(bus.dispatch(), 5u);
  EXPECT_EQ(seen, (std::vector<std::string>{"ping0", "ping1", "ping2", "pong0", "pong1"}));
}

TEST(Bus, TapSeesEveryMessageWithItsTopicTimeAndSequence) {
  Bus bus;
  std::vector<std::string> log;
  bus.tap([&](const Envelope& e) {
    log.push_back(e.topic + "@" + std::to_string(e.sequence) + "/" + std::to_string(int(e.t_s)));
  });
  bus.set_time(3);
  bus.publish(Ping{});
  bus.set_time(4);
  bus.publish(Pong{});
  bus.dispatch();
  EXPECT_EQ(log, (std::vector<std::string>{"ping@0/3", "pong@1/4"}));
}

TEST(Bus, AFeedbackLoopIsBounded) {
  Bus bus;
  bus.subscribe<Ping>([&](const Ping& p, double) { bus.publish(Ping{p.n + 1}); });
  bus.publish(Ping{});
  EXPECT_EQ(bus.dispatch(100), 100u);
  EXPECT_EQ(bus.pending(), 1u);
}

}  // namespace
}  // namespace haven::runtime
