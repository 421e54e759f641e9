#include "haven/runtime/scheduler.hpp"

#include <gtest/gtest.h>

namespace haven::runtime {
namespace {

// The paper's rates: executive 10 Hz, monitors 1 Hz, diagnosis 0.5 Hz, decision every 2 s.
TEST(Scheduler, RunsEachAppAtItsRate) {
  Scheduler s(0.1);
  int executive = 0, monitor = 0, diagnosis = 0, decision = 0;
  s.add("executive", 0.1, 0, [&](double) { ++executive; });
  s.add("monitor", 1.0, 0, [&](double) { ++monitor; });
  s.add("diagnosis", 2.0, 0.1, [&](double) { ++diagnosis; });
  s.add("decision", 2.0, 0.2, [&](double) { ++decision; });
  EXPECT_EQ(s.run(9.95), RunEnd::reached_end_time);  // ticks 0..99
  EXPECT_EQ(executive, 100);
  EXPECT_EQ(monitor, 10);
  EXPECT_EQ(diagnosis, 5);
  EXPECT_EQ(decision, 5);
}

TEST(Scheduler, AppsOfOneTickRunInTheOrderAdded) {
  Scheduler s(0.5);
  std::string order;
  s.add("a", 1, 0, [&](double) { order += 'a'; });
  s.add("b", 0.5, 0, [&](double) { order += 'b'; });
  s.run(1.0);
  EXPECT_EQ(order, "abbab");
}

TEST(Scheduler, StopsWhenAskedAndResumesWhereItStopped) {
  Scheduler s(1.0);
  std::vector<double> times;
  s.add("x", 1, 0, [&](double t) { times.push_back(t); });
  EXPECT_EQ(s.run(100, [&] { return times.size() == 3; }), RunEnd::stopped);
  EXPECT_EQ(times, (std::vector<double>{0, 1, 2}));
  s.run(4);
  EXPECT_EQ(times, (std::vector<double>{0, 1, 2, 3, 4}));
}

TEST(Scheduler, PaceIsCalledBeforeEveryTick) {
  Scheduler s(0.25);
  std::vector<double> paced;
  s.run(1.0, {}, [&](double t) { paced.push_back(t); });
  EXPECT_EQ(paced, (std::vector<double>{0, 0.25, 0.5, 0.75, 1.0}));
}

}  // namespace
}  // namespace haven::runtime
