#include "core/util/fs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/util/check.h"

namespace host3r::core {
namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("host3r_fs_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(AtomicWrite, RoundTripsAndLeavesNoTempFiles) {
  const fs::path dir = fresh_dir("roundtrip");
  const fs::path file = dir / "sub" / "a.txt";
  write_file_atomic(file, std::string_view("hello"));
  EXPECT_EQ(read_file_text(file), "hello");
  write_file_atomic(file, std::string_view("replaced"));
  EXPECT_EQ(read_file_text(file), "replaced");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "sub")) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(AtomicWrite, FailedWriterKeepsThePreviousFile) {
  const fs::path dir = fresh_dir("failed");
  const fs::path file = dir / "keep.txt";
  write_file_atomic(file, std::string_view("old"));
  EXPECT_THROW(write_atomic_via(file,
                                [](const fs::path& tmp) {
                                  write_file_atomic(tmp, std::string_view("partial"));
                                  throw InputError("writer failed");
                                }),
               InputError);
  EXPECT_EQ(read_file_text(file), "old");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(ReadFile, MissingFileNamesThePath) {
  EXPECT_THAT([] { read_file_bytes("/nonexistent/host3r/x.bin"); },
              testing::ThrowsMessage<InputError>(testing::HasSubstr("/nonexistent/host3r/x.bin")));
}

TEST(ReadFile, FolderGivenForAFileIsAnErrorNamingIt) {
  // Before: std::bad_alloc ("unexpected error", no path) from the folder's nonsense size.
  const fs::path dir = fresh_dir("folder_as_file");
  EXPECT_THAT([&] { read_file_bytes(dir); },
              testing::ThrowsMessage<InputError>(testing::HasSubstr(dir.string() + ": is a folder, expected a file")));
  EXPECT_THAT([&] { read_file_text(dir); }, testing::ThrowsMessage<InputError>(testing::HasSubstr("is a folder")));
  fs::remove_all(dir);
}

TEST(EnsureDirectory, FileInTheWayIsAnError) {
  const fs::path dir = fresh_dir("inway");
  write_file_atomic(dir / "f", std::string_view("x"));
  EXPECT_THAT([&] { ensure_directory(dir / "f"); },
              testing::ThrowsMessage<InputError>(testing::HasSubstr("a file is in the way")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace host3r::core
