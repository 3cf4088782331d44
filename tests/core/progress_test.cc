#include "pebbledem/core/progress.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "../test_support.h"

namespace pebbledem {
namespace {

TEST(FormatProgress, ShowsBarCountRateAndTimeLeft) {
  // 30 of 100 in 12 s: 2.5 per second, 70 left take 28 s.
  EXPECT_EQ(FormatProgress("settle", "steps", 30, 100, 12.0, 10),
            "settle [###.......] 30/100 (30%) 2.5 steps/s, 28.0 s left");
}

TEST(FormatProgress, LongTimesInMinutesAndHours) {
  // 1 of 1000 in 10 s: 999 left at 0.1/s = 9990 s = 2 h 46.5 min.
  EXPECT_EQ(FormatProgress("run", "steps", 1, 1000, 10.0, 0),
            "run 1/1000 (0%) 0.1 steps/s, 2 h 46 min left");
  EXPECT_EQ(FormatProgress("run", "steps", 10, 100, 10.0, 0),
            "run 10/100 (10%) 1 steps/s, 1 min 30 s left");
}

TEST(FormatProgress, NothingDoneYetHasUnknownTimeLeft) {
  EXPECT_EQ(FormatProgress("fill", "clumps", 0, 10, 0.0, 4),
            "fill [....] 0/10 (0%) 0 clumps/s, ? left");
}

TEST(Progress, PlainLinesWhenNotATerminal) {
  testing::TempDir dir;
  const auto path = dir / "log.txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  {
    Progress p("compress", "steps", 4, {.out = f, .plain_interval_s = 1e9});
    p.Advance(2);  // within the interval: no line
    p.Advance(2);
  }  // Finish draws the final state
  std::fclose(f);
  const std::string text = testing::ReadFile(path);
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_NE(text.find("compress 4/4 (100%)"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
}

// A line drawn at the last step is not drawn again by Finish: a run's log ended with its final
// progress line twice (a new user's report).
TEST(Progress, TheFinalStateIsOneLine) {
  testing::TempDir dir;
  const auto path = dir / "log.txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  {
    Progress p("rain", "clumps", 4, {.out = f, .plain_interval_s = 0.0});
    p.Advance(2);
    p.Advance(2);  // drawn (the interval is 0): 4/4
  }                // Finish: nothing new to say
  std::fclose(f);
  const std::string text = testing::ReadFile(path);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2) << text;
  EXPECT_NE(text.find("rain 2/4"), std::string::npos) << text;
  EXPECT_NE(text.find("rain 4/4"), std::string::npos) << text;
}

TEST(Progress, QuietDrawsNothing) {
  testing::TempDir dir;
  const auto path = dir / "log.txt";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  {
    Progress p("compress", "steps", 4, {.out = f, .quiet = true});
    p.Advance(4);
  }
  std::fclose(f);
  EXPECT_TRUE(testing::ReadFile(path).empty());
}

}  // namespace
}  // namespace pebbledem
