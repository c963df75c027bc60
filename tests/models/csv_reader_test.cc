#include "models/io/csv_reader.h"

#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

namespace graspd::models {
namespace {

void ExpectError(absl::string_view text, const std::string& fragment) {
  auto t = ParseNumericCsv(text, "demos.csv");
  ASSERT_FALSE(t.ok()) << "expected an error containing: " << fragment;
  EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(t.status().message().find(fragment), std::string::npos) << t.status();
}

TEST(CsvReaderTest, ParsesHeaderRowsQuotesAndCrLf) {
  auto t = ParseNumericCsv("a, \"b\" ,c\r\n1,2.5,-3e-2\r\n\r\n4, 5 ,6\n", "x.csv");
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->columns.size(), 3u);
  EXPECT_EQ(t->columns[1], "b");
  ASSERT_EQ(t->values.rows(), 2);
  EXPECT_EQ(t->values(0, 2), -0.03);
  EXPECT_EQ(t->values(1, 1), 5.0);
  EXPECT_EQ(t->lines[1], 4);  // the blank line 3 is skipped
  EXPECT_EQ(t->ColumnIndex("c"), 2);
  EXPECT_EQ(t->ColumnIndex("zz"), -1);
  auto bom = ParseNumericCsv("\xEF\xBB\xBFtask_label,x\n1,2\n");
  ASSERT_TRUE(bom.ok());
  EXPECT_EQ(bom->columns[0], "task_label");
}

TEST(CsvReaderTest, BadCellsNameLineRowAndColumn) {
  ExpectError("a,b,c\n1,2,3\n4,,6\n", "demos.csv line 3 (data row 1), column 1 'b': missing value");
  ExpectError("a,b,c\n1,2,3\n4,5,nan\n", "line 3 (data row 1), column 2 'c': 'nan' is not a finite number");
  ExpectError("a,b,c\n1,x2,3\n", "line 2 (data row 0), column 1 'b': 'x2' is not a number");
  ExpectError("a,b,c\n1,2.5.1,3\n", "column 1 'b': '2.5.1' is not a number");
  ExpectError("a,b,c\n1,2,1e999\n", "column 2 'c': '1e999' is not a finite number");
  ExpectError("a,b,c\n1,2\n", "line 2 (data row 0): 2 cells, the header has 3");
  ExpectError("a,b,a\n1,2,3\n", "'a' is a duplicate");
  ExpectError("a,,c\n", "header column 1 has no name");
  ExpectError("\n\n", "no header");
}

TEST(CsvReaderTest, TrainingSetFromTableSplitsColumnsByRole) {
  auto t = ParseNumericCsv(
      "id,f0,h0,h1,energy,epsilon,task_label,success\n"
      "0,0.5,0.2,0.8,1.5,0.1,1,0\n"
      "1,0.7,0.6,0.4,2.5,0.3,0,1\n");
  ASSERT_TRUE(t.ok());
  CsvTrainingColumns cols;
  cols.metric_columns = {"epsilon", "energy"};
  cols.histogram_columns = {"h0", "h1"};
  cols.ignore_columns = {"id"};
  auto data = TrainingSetFromTable(*t, cols);
  ASSERT_TRUE(data.ok()) << data.status();
  EXPECT_EQ(data->feature_names, (std::vector<std::string>{"f0", "h0", "h1"}));
  EXPECT_EQ(data->histogram_mask, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(data->metric_names, (std::vector<std::string>{"epsilon", "energy"}));
  EXPECT_EQ(data->metrics(1, 1), 2.5);
  EXPECT_EQ(data->task_labels[0], 1);
  EXPECT_EQ(data->success_labels[1], 1);
  EXPECT_EQ(data->features(1, 0), 0.7);

  auto bad = ParseNumericCsv("f0,task_label\n0.5,1\n0.1,0.5\n", "d.csv");
  ASSERT_TRUE(bad.ok());
  auto r = TrainingSetFromTable(*bad, {}, "d.csv");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("d.csv line 3 (data row 1), column 1 'task_label': label 0.5 is not 0 or 1"),
            std::string::npos)
      << r.status();
  CsvTrainingColumns missing;
  missing.metric_columns = {"nope"};
  EXPECT_NE(TrainingSetFromTable(*t, missing).status().message().find("no metric column 'nope'"),
            std::string::npos);
}

TEST(CsvReaderTest, ReadsFilesAndOneClassDataFailsTraining) {
  const std::string path = ::testing::TempDir() + "/one_class.csv";
  {
    std::ofstream out(path);
    out << "f0,f1,task_label\n";
    for (int i = 0; i < 10; ++i) out << i << "," << 2 * i << ",1\n";
  }
  auto t = ReadNumericCsv(path);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->values.rows(), 10);
  auto data = TrainingSetFromTable(*t, {});
  ASSERT_TRUE(data.ok());
  TrainOptions o;
  o.task = "t";
  auto r = Train(*data, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("all 10 rows are class 1"), std::string::npos) << r.status();
  std::remove(path.c_str());
  EXPECT_EQ(ReadNumericCsv(path).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace graspd::models
