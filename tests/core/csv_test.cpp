#include "core/csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/error_matchers.h"

namespace lidarpr {
namespace {

using Cells = std::vector<std::string>;
using ::testing::HasSubstr;
using testing::message_of;

TEST(Csv, PlainCellsSplitAtEveryComma) {
  EXPECT_EQ(split_csv_line("a,b,c"), (Cells{"a", "b", "c"}));
  EXPECT_EQ(split_csv_line("a,,c"), (Cells{"a", "", "c"}));
  EXPECT_EQ(split_csv_line("a,b,"), (Cells{"a", "b", ""}));
  EXPECT_EQ(split_csv_line(",a"), (Cells{"", "a"}));
  EXPECT_EQ(split_csv_line(","), (Cells{"", ""}));
  EXPECT_EQ(split_csv_line("a"), (Cells{"a"}));
  EXPECT_EQ(split_csv_line(""), Cells{});
}

TEST(Csv, QuotedCellsAsRfc4180WritesThem) {
  EXPECT_EQ(split_csv_line("\"dataset\",\"sequence\""), (Cells{"dataset", "sequence"}));
  EXPECT_EQ(split_csv_line("\"a,b\",c"), (Cells{"a,b", "c"}));
  EXPECT_EQ(split_csv_line("\"say \"\"hi\"\"\",x"), (Cells{"say \"hi\"", "x"}));
  EXPECT_EQ(split_csv_line("\"\",x,\"\""), (Cells{"", "x", ""}));
  EXPECT_EQ(split_csv_line("x,\"y\","), (Cells{"x", "y", ""}));
}

TEST(Csv, BrokenQuotesAreErrorsNamingTheColumn) {
  EXPECT_THAT(message_of([] { split_csv_line("a,\"b,c"); }),
              HasSubstr("the quote opened at column 3 is not closed on its line"));
  EXPECT_THAT(message_of([] { split_csv_line("\"a\"b,c"); }),
              HasSubstr("column 4: text after the closing quote"));
}

TEST(Csv, ByteOrderMarkIsDropped) {
  EXPECT_EQ(without_byte_order_mark("\xEF\xBB\xBF"
                                    "dataset"),
            "dataset");
  EXPECT_EQ(without_byte_order_mark("dataset"), "dataset");
}

}  // namespace
}  // namespace lidarpr
