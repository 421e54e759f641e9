#include "haven/core/file.hpp"

#include <gtest/gtest.h>

namespace haven::core {
namespace {

TEST(File, AtomicWriteReplacesAndReadsBack) {
  const auto dir = std::filesystem::temp_directory_path() / "haven_file_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "out.txt";
  ASSERT_TRUE(write_file_atomically(path, "first"));
  ASSERT_TRUE(write_file_atomically(path, "second"));
  auto text = read_text_file(path);
  ASSERT_TRUE(text);
  EXPECT_EQ(*text, "second");
  std::filesystem::remove_all(dir);
}

TEST(File, MissingFileIsUnreadable) {
  auto text = read_text_file("/nonexistent/haven/file.yaml");
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().kind, ErrorKind::unreadable);
  EXPECT_NE(text.error().message.find("/nonexistent/haven/file.yaml"), std::string::npos);
}

TEST(File, WriteIntoMissingFolderFailsWithoutLeavingAFile) {
  auto r = write_file_atomically("/nonexistent/haven/out.json", "x");
  ASSERT_FALSE(r);
  EXPECT_FALSE(std::filesystem::exists("/nonexistent/haven/out.json"));
}

}  // namespace
}  // namespace haven::core
