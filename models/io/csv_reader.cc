#include "models/io/csv_reader.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/match.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace graspd::models {
namespace {

absl::string_view Trim(absl::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::string Where(absl::string_view source, int line, int row, int col, const std::string& name) {
  return absl::StrCat(source, " line ", line, " (data row ", row, "), column ", col, " '", name, "'");
}

}  // namespace

int NumericTable::ColumnIndex(const std::string& name) const {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c] == name) return static_cast<int>(c);
  }
  return -1;
}

absl::StatusOr<NumericTable> ParseNumericCsv(absl::string_view text, absl::string_view source) {
  NumericTable table;
  std::vector<std::vector<double>> rows;
  if (absl::StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte-order mark
  int line_no = 0;
  bool have_header = false;
  for (absl::string_view raw : absl::StrSplit(text, '\n')) {
    ++line_no;
    const absl::string_view line = Trim(raw);
    if (line.empty()) continue;
    std::vector<absl::string_view> cells = absl::StrSplit(raw, ',');
    if (!have_header) {
      std::set<std::string> seen;
      for (std::size_t c = 0; c < cells.size(); ++c) {
        std::string name(Trim(cells[c]));
        if (name.empty()) {
          return absl::InvalidArgumentError(
              absl::StrCat(source, " line ", line_no, ": header column ", c, " has no name"));
        }
        if (!seen.insert(name).second) {
          return absl::InvalidArgumentError(
              absl::StrCat(source, " line ", line_no, ": header column ", c, " '", name, "' is a duplicate"));
        }
        table.columns.push_back(std::move(name));
      }
      have_header = true;
      continue;
    }
    const int row = static_cast<int>(rows.size());
    if (cells.size() != table.columns.size()) {
      return absl::InvalidArgumentError(absl::StrCat(source, " line ", line_no, " (data row ", row, "): ",
                                                     cells.size(), " cells, the header has ",
                                                     table.columns.size()));
    }
    std::vector<double> values(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string cell(Trim(cells[c]));
      const std::string where = Where(source, line_no, row, static_cast<int>(c), table.columns[c]);
      if (cell.empty()) return absl::InvalidArgumentError(absl::StrCat(where, ": missing value"));
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end != cell.c_str() + cell.size()) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": '", cell, "' is not a number"));
      }
      if (!std::isfinite(v)) {  // nan, inf, or overflow to inf
        return absl::InvalidArgumentError(absl::StrCat(where, ": '", cell, "' is not a finite number"));
      }
      values[c] = v;
    }
    rows.push_back(std::move(values));
    table.lines.push_back(line_no);
  }
  if (!have_header) return absl::InvalidArgumentError(absl::StrCat(source, ": no header line"));
  table.values.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(table.columns.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      table.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
    }
  }
  return table;
}

absl::StatusOr<NumericTable> ReadNumericCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open CSV file '", path, "'"));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return ParseNumericCsv(buffer.str(), path);
}

absl::StatusOr<TrainingSet> TrainingSetFromTable(const NumericTable& table, const CsvTrainingColumns& columns,
                                                 absl::string_view source) {
  const auto require = [&](const std::string& name, const char* role) -> absl::StatusOr<int> {
    const int c = table.ColumnIndex(name);
    if (c < 0) return absl::InvalidArgumentError(absl::StrCat(source, ": no ", role, " column '", name, "'"));
    return c;
  };
  const Eigen::Index n = table.values.rows();
  // A 0/1 label column into *out, naming the line and column of any other value.
  const auto labels = [&](int c, Eigen::VectorXi* out) -> absl::Status {
    out->resize(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const double v = table.values(r, c);
      if (v != 0.0 && v != 1.0) {
        const int line = r < static_cast<Eigen::Index>(table.lines.size()) ? table.lines[r] : -1;
        return absl::InvalidArgumentError(absl::StrCat(Where(source, line, static_cast<int>(r), c, table.columns[c]),
                                                       ": label ", v, " is not 0 or 1"));
      }
      (*out)[r] = static_cast<int>(v);
    }
    return absl::OkStatus();
  };

  TrainingSet data;
  absl::StatusOr<int> task_col = require(columns.task_label_column, "task label");
  if (!task_col.ok()) return task_col.status();
  if (absl::Status s = labels(*task_col, &data.task_labels); !s.ok()) return s;

  std::set<int> non_features = {*task_col};
  const int success_col = table.ColumnIndex(columns.success_column);
  if (success_col >= 0) non_features.insert(success_col);
  std::vector<int> metric_cols;
  for (const std::string& name : columns.metric_columns) {
    absl::StatusOr<int> c = require(name, "metric");
    if (!c.ok()) return c.status();
    metric_cols.push_back(*c);
    non_features.insert(*c);
  }
  for (const std::string& name : columns.ignore_columns) {
    absl::StatusOr<int> c = require(name, "ignored");
    if (!c.ok()) return c.status();
    non_features.insert(*c);
  }
  std::vector<int> feature_cols;
  for (int c = 0; c < static_cast<int>(table.columns.size()); ++c) {
    if (!non_features.count(c)) feature_cols.push_back(c);
  }
  if (feature_cols.empty()) return absl::InvalidArgumentError(absl::StrCat(source, ": no feature columns"));
  const std::set<std::string> histograms(columns.histogram_columns.begin(), columns.histogram_columns.end());
  for (const std::string& name : histograms) {
    const int c = table.ColumnIndex(name);
    if (c < 0 || non_features.count(c)) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": histogram column '", name, "' is not a feature column"));
    }
  }
  data.features.resize(n, static_cast<Eigen::Index>(feature_cols.size()));
  for (std::size_t j = 0; j < feature_cols.size(); ++j) {
    data.features.col(static_cast<Eigen::Index>(j)) = table.values.col(feature_cols[j]);
    data.feature_names.push_back(table.columns[feature_cols[j]]);
    data.histogram_mask.push_back(histograms.count(table.columns[feature_cols[j]]) > 0);
  }
  if (!metric_cols.empty()) {
    if (success_col < 0) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": metric columns given but no success column '",
                                                     columns.success_column, "'"));
    }
    if (absl::Status s = labels(success_col, &data.success_labels); !s.ok()) return s;
    data.metrics.resize(n, static_cast<Eigen::Index>(metric_cols.size()));
    for (std::size_t j = 0; j < metric_cols.size(); ++j) {
      data.metrics.col(static_cast<Eigen::Index>(j)) = table.values.col(metric_cols[j]);
      data.metric_names.push_back(table.columns[metric_cols[j]]);
    }
  }
  return data;
}

}  // namespace graspd::models
