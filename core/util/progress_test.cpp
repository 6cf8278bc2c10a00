#include "core/util/progress.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

namespace host3r::core {
namespace {

TEST(FormatDuration, MinutesAndHours) {
  EXPECT_EQ(format_duration(0), "00:00");
  EXPECT_EQ(format_duration(75.4), "01:15");
  EXPECT_EQ(format_duration(3725), "1:02:05");
  EXPECT_EQ(format_duration(-1), "--:--");
}

TEST(Progress, CountsRateAndEta) {
  Progress progress("items", 100, {.enabled = false});
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  progress.advance(50);
  EXPECT_EQ(progress.done(), 50);
  EXPECT_GT(progress.rate(), 0.0);
  // Half done: the ETA is about the elapsed time.
  EXPECT_NEAR(progress.eta_s(), progress.elapsed_s(), 0.05);
  EXPECT_THAT(progress.line(), testing::StartsWith("items  50/100  50.0%"));
  EXPECT_THAT(progress.line(), testing::HasSubstr("ETA"));
}

TEST(Progress, PrintsOneLinePerIntervalWhenNotATerminal) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress progress("job", 1000, {.log_interval_s = 3600.0, .stream = f});
    for (int i = 0; i < 1000; ++i) progress.advance();
  }  // the destructor prints the final line
  std::rewind(f);
  char buf[4096] = {};
  const size_t n = std::fread(buf, 1, sizeof(buf) - 1, f);
  std::fclose(f);
  const std::string out(buf, n);
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  EXPECT_THAT(out, testing::StartsWith("job  1000/1000  100.0%"));
}

TEST(Progress, ThreadSafeAdvance) {
  Progress progress("threads", 0, {.enabled = false});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 10000; ++i) progress.advance();
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(progress.done(), 40000);
  EXPECT_LT(progress.eta_s(), 0.0);  // unknown total
}

}  // namespace
}  // namespace host3r::core
