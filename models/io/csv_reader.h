#pragma once
// Numeric CSV tables for training data (graspctl train).
//
// Format: the first non-empty line is a header of column names; every other non-empty line is
// one row with exactly as many comma-separated cells as the header. Cells are trimmed of spaces
// and tabs; a cell wrapped in double quotes has them removed (no embedded commas or quotes).
// "\r\n" line ends and a leading UTF-8 byte-order mark are accepted. Every data cell must
// parse completely as a finite decimal number (std::strtod); an empty cell, "nan", "inf" or
// text is an error that names the source, the line number (1-based, counting the header), the
// data row (0-based) and the column (name and 0-based index), e.g.
//   demos.csv line 7 (data row 5), column 3 'grasp_energy': missing value
//
// TrainingSetFromTable splits a table into a TrainingSet by column names.

#include <string>
#include "absl/strings/string_view.h"
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "models/task/trainer.h"

namespace graspd::models {

struct NumericTable {
  std::vector<std::string> columns;  ///< header names, unique
  Eigen::MatrixXd values;            ///< rows x columns.size()
  std::vector<int> lines;            ///< file line of each row (1-based), for later messages

  /// Index of `name` in columns, or -1.
  int ColumnIndex(const std::string& name) const;
};

/// Parses CSV text. `source` names the text in messages (e.g. the file name).
/// @return INVALID_ARGUMENT for no header, duplicate or empty column names, a row with the wrong
///         number of cells, or a cell that is missing / not a finite number.
absl::StatusOr<NumericTable> ParseNumericCsv(absl::string_view text, absl::string_view source = "csv");

/// Reads and parses a file; NOT_FOUND if it cannot be opened.
absl::StatusOr<NumericTable> ReadNumericCsv(const std::string& path);

/// Which columns of a table play which role. Every column that is not a label, a metric or
/// ignored is a feature, in table order.
struct CsvTrainingColumns {
  std::string task_label_column = "task_label";  ///< required, 0/1
  std::string success_column = "success";        ///< 0/1; absent column = no GP
  std::vector<std::string> metric_columns;       ///< GP inputs, in this order; empty = no GP
  std::vector<std::string> histogram_columns;    ///< feature columns that are not standardized
  std::vector<std::string> ignore_columns;       ///< e.g. "object_id"
};

/// @return INVALID_ARGUMENT naming the line and column of a label that is not 0 or 1, or a
///         named column that is missing (required labels, metrics, histogram columns).
///         Metrics and success labels come from the same rows as the features.
absl::StatusOr<TrainingSet> TrainingSetFromTable(const NumericTable& table, const CsvTrainingColumns& columns,
                                                 absl::string_view source = "csv");

}  // namespace graspd::models
