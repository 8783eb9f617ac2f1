#include "core/progress.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>
#include <vector>

namespace lidarpr {
namespace {

using ::testing::HasSubstr;

std::string read_all(std::FILE* file) {
  std::rewind(file);
  std::string text;
  char chunk[512];
  std::size_t got;
  while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0) text.append(chunk, got);
  return text;
}

TEST(Progress, FormatsDurations) {
  EXPECT_EQ(ProgressBar::format_duration(0), "0:00");
  EXPECT_EQ(ProgressBar::format_duration(65), "1:05");
  EXPECT_EQ(ProgressBar::format_duration(3723), "1:02:03");
  EXPECT_EQ(ProgressBar::format_duration(-1), "?");
}

TEST(Progress, PlainLinesCountEveryStepAcrossThreads) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    ProgressBar bar("caching", 400, ProgressMode::kLines, 1000.0, file);
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t) {
      workers.emplace_back([&] {
        for (int i = 0; i < 100; ++i) bar.advance();
      });
    }
    for (auto& worker : workers) worker.join();
    bar.set_status("loss 0.25");
    EXPECT_EQ(bar.done(), 400u);
  }
  const std::string text = read_all(file);
  std::fclose(file);
  // The interval is long, so only the final line is printed: no terminal escapes.
  EXPECT_THAT(text, HasSubstr("caching [########################] 100% 400/400"));
  EXPECT_THAT(text, HasSubstr("loss 0.25"));
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1);
}

TEST(Progress, OffPrintsNothing) {
  std::FILE* file = std::tmpfile();
  {
    ProgressBar bar("quiet", 10, ProgressMode::kOff, 0.0, file);
    bar.advance(10);
  }
  EXPECT_EQ(read_all(file), "");
  std::fclose(file);
}

TEST(Progress, BarModeRedrawsInPlace) {
  std::FILE* file = std::tmpfile();
  {
    ProgressBar bar("epoch 1", 0, ProgressMode::kBar, 0.0, file);
    bar.advance(3);
  }
  const std::string text = read_all(file);
  std::fclose(file);
  EXPECT_THAT(text, HasSubstr("\r\033[Kepoch 1 3 "));
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace lidarpr
