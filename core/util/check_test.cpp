#include "core/util/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/util/log.h"

namespace host3r::core {
namespace {

TEST(Check, PassingCheckDoesNothing) {
  int evaluations = 0;
  HOST3R_CHECK(++evaluations == 1);
  EXPECT_EQ(evaluations, 1);
}

TEST(CheckDeathTest, FailingCheckAbortsWithConditionFileAndLine) {
  EXPECT_DEATH(HOST3R_CHECK(1 + 1 == 3), "internal check failed: 1 \\+ 1 == 3 at .*check_test.cpp:[0-9]+");
  EXPECT_DEATH(HOST3R_CHECK_MSG(false, "value {}", 42), "check_test.cpp:[0-9]+: value 42");
}

TEST(InputError, FormatsItsMessage) {
  try {
    throw_input_error("{}: expected {}, got {}", "a.yaml", 3, 4);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "a.yaml: expected 3, got 4");
  }
}

TEST(LogLevel, ParsesKnownNamesAndRejectsOthers) {
  EXPECT_EQ(parse_log_level("debug"), LogLevel::kDebug);
  EXPECT_EQ(parse_log_level("off"), LogLevel::kOff);
  EXPECT_THAT([] { parse_log_level("loud"); },
              testing::ThrowsMessage<InputError>(testing::HasSubstr("'loud'")));
}

}  // namespace
}  // namespace host3r::core
