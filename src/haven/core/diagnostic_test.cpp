#include "haven/core/diagnostic.hpp"

#include <gtest/gtest.h>

namespace haven::core {
namespace {

TEST(Diagnostics, FormatsLikeACompiler) {
  Diagnostics d;
  d.error({"model.fml.yaml", 12, 7}, "unknown fault 'stuk'", "did you mean 'stuck'?");
  d.warning({"model.fml.yaml", 3, 0}, "fault 'x' reaches no test");
  EXPECT_EQ(d.error_count(), 1u);
  EXPECT_EQ(d.warning_count(), 1u);
  EXPECT_EQ(d.format_all(),
            "model.fml.yaml:12:7: error: unknown fault 'stuk' (did you mean 'stuck'?)\n"
            "model.fml.yaml:3: warning: fault 'x' reaches no test\n");
}

}  // namespace
}  // namespace haven::core
