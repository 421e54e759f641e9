#include "tests/cli/run_haven.hpp"
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace haven::testing {
namespace {

using ::testing::HasSubstr;

TEST(Cli, VersionPrintsTheVersion) {
  auto r = run_haven({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("haven "));
}

TEST(Cli, NoSubcommandIsAUsageError) {
  auto r = run_haven({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("subcommand"));
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  auto r = run_haven({"fly-to-the-moon"});
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace haven::testing
