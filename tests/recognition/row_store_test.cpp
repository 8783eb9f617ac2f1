// RowStore: rows read back as written across chunk boundaries, never moved by later
// appends, and readable by another thread up to published() while the owner appends.
#include "recognition/row_store.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

namespace lidarpr::recognition {
namespace {

/// Row i's component j: a value no other (i, j) has.
float value(std::size_t i, std::size_t j) {
  return static_cast<float>(i) * 1000.0f + static_cast<float>(j);
}

std::vector<float> row_of(std::size_t i, std::size_t width) {
  std::vector<float> row(width);
  for (std::size_t j = 0; j < width; ++j) row[j] = value(i, j);
  return row;
}

TEST(RowStore, RowsReadBackAndStayWhereTheyWereWritten) {
  constexpr std::size_t kWidth = 100;  // 655 rows a chunk: boundaries at 655, 1310, ...
  RowStore store(kWidth);
  const float* first = nullptr;
  for (std::size_t i = 0; i < 3000; ++i) {
    store.append(row_of(i, kWidth).data());
    if (i == 0) first = store.row(0);
  }
  EXPECT_EQ(store.size(), 3000u);
  EXPECT_EQ(store.row(0), first);  // not moved by 2999 appends
  for (std::size_t i = 0; i < 3000; ++i) {
    ASSERT_EQ(store.row(i)[0], value(i, 0));
    ASSERT_EQ(store.row(i)[kWidth - 1], value(i, kWidth - 1));
  }
  // The runs of a range that starts and ends inside chunks cover it once, in order.
  std::size_t next = 600;
  std::size_t runs = 0;
  store.runs(600, 2000, [&](const float* rows, std::size_t count) {
    for (std::size_t r = 0; r < count; ++r, ++next) {
      ASSERT_EQ(rows[r * kWidth + 7], value(next, 7));
    }
    ++runs;
  });
  EXPECT_EQ(next, 2000u);
  EXPECT_EQ(runs, 4u);  // 600-654, 655-1309, 1310-1964, 1965-1999
  EXPECT_EQ(store.bytes(), 5u * 655 * kWidth * sizeof(float));
  // copy() gives the same range back as one array; append() of several rows at once as
  // one by one.
  std::vector<float> copied((2000 - 600) * kWidth);
  store.copy(600, 2000, copied.data());
  EXPECT_EQ(copied[0], value(600, 0));
  EXPECT_EQ(copied[(654 - 600) * kWidth + kWidth - 1], value(654, kWidth - 1));
  EXPECT_EQ(copied[(655 - 600) * kWidth], value(655, 0));
  EXPECT_EQ(copied.back(), value(1999, kWidth - 1));
  RowStore again(kWidth);
  again.append(copied.data(), 1400);
  ASSERT_EQ(again.size(), 1400u);
  EXPECT_EQ(again.row(700)[3], value(1300, 3));
  EXPECT_EQ(again.row(1399)[kWidth - 1], value(1999, kWidth - 1));
}

// A reader thread sums every published row while the owner appends (a background IVF
// training reads its snapshot so): every row it sees is complete.
TEST(RowStore, AnotherThreadReadsPublishedRowsWhileTheOwnerAppends) {
  constexpr std::size_t kWidth = 64;
  constexpr std::size_t kRows = 50000;
  RowStore store(kWidth);
  std::atomic<bool> done{false};
  std::size_t checked = 0;
  bool complete = true;
  std::thread reader([&] {
    std::size_t from = 0;
    while (!done.load() || from < store.published()) {
      const std::size_t to = store.published();
      store.runs(from, to, [&](const float* rows, std::size_t count) {
        for (std::size_t r = 0; r < count; ++r) {
          const std::size_t i = from + r;
          complete = complete && rows[r * kWidth] == value(i, 0) &&
                     rows[r * kWidth + kWidth - 1] == value(i, kWidth - 1);
        }
        from += count;
      });
      checked = from;
    }
  });
  for (std::size_t i = 0; i < kRows; ++i) store.append(row_of(i, kWidth).data());
  done = true;
  reader.join();
  EXPECT_EQ(checked, kRows);
  EXPECT_TRUE(complete);
}

}  // namespace
}  // namespace lidarpr::recognition
