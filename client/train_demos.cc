#include "client/train_demos.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <vector>

#include <Eigen/Geometry>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/gripper.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/pipeline.h"

namespace graspd::client {
namespace {

struct Row {
  int line = 0;
  std::string cloud;
  grasp::Grasp grasp;
  int label = 0;
  int success = -1;  // -1 = no success column
};

absl::StatusOr<std::vector<Row>> ReadRows(const std::filesystem::path& csv, const DemoDirOptions& options,
                                          std::size_t* skipped) {
  std::ifstream in(csv);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", csv.string()));
  std::string line;
  if (!std::getline(in, line)) return absl::InvalidArgumentError(absl::StrCat(csv.string(), ": empty"));
  const std::vector<std::string> header = absl::StrSplit(line, ',');
  std::map<std::string, int> col;
  for (int c = 0; c < static_cast<int>(header.size()); ++c) col[header[c]] = c;
  const bool gen_data = !col.count("cloud") && col.count("object") && col.count("view");
  std::vector<std::string> required = {"px", "py", "pz", "qx", "qy", "qz", "qw", "width_m", options.label_column};
  if (!gen_data) required.push_back("cloud");
  for (const std::string& name : required) {
    if (!col.count(name)) {
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), ": no column '", name, "' (need cloud or object+view, ",
                                                     "px..qw, width_m and the label column)"));
    }
  }
  const bool has_success = col.count(options.success_column) > 0;
  std::vector<Row> rows;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::vector<std::string> cells = absl::StrSplit(line, ',');
    if (cells.size() != header.size()) {
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), " line ", number, ": ", cells.size(),
                                                     " cells, header has ", header.size()));
    }
    auto value = [&](const std::string& name, double* v) -> absl::Status {
      const std::string& cell = cells[col.at(name)];
      if (absl::SimpleAtod(cell, v) && std::isfinite(*v)) return absl::OkStatus();
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), " line ", number, " column ", col.at(name) + 1, " (",
                                                     name, "): '", cell, "' is not a finite number"));
    };
    if (cells[col.at(options.label_column)].empty()) {
      ++*skipped;
      continue;
    }
    Row row;
    row.line = number;
    row.cloud = gen_data ? absl::StrCat("clouds/", cells[col.at("object")], "_v", cells[col.at("view")], ".pcd")
                         : cells[col.at("cloud")];
    double v[9];
    const char* names[] = {"px", "py", "pz", "qx", "qy", "qz", "qw", "width_m"};
    for (int k = 0; k < 8; ++k) {
      if (absl::Status s = value(names[k], &v[k]); !s.ok()) return s;
    }
    if (absl::Status s = value(options.label_column, &v[8]); !s.ok()) return s;
    if (v[8] != 0.0 && v[8] != 1.0) {
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), " line ", number, " (", options.label_column,
                                                     "): label ", v[8], " is not 0 or 1"));
    }
    const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), " line ", number, ": quaternion norm ", q.norm(),
                                                     " is not 1"));
    }
    row.grasp.id = static_cast<std::uint32_t>(rows.size());
    row.grasp.position = Eigen::Vector3d(v[0], v[1], v[2]);
    row.grasp.rotation = q.normalized().toRotationMatrix();
    row.grasp.width_m = v[7];
    if (absl::Status s = grasp::ValidateGrasp(row.grasp); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(csv.string(), " line ", number, ": ", s.message()));
    }
    row.label = static_cast<int>(v[8]);
    if (has_success) {
      double s = 0;
      if (absl::Status st = value(options.success_column, &s); !st.ok()) return st;
      row.success = s > 0.5 ? 1 : 0;
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) return absl::InvalidArgumentError(absl::StrCat(csv.string(), ": no labelled rows"));
  return rows;
}

}  // namespace

absl::StatusOr<models::TrainingSet> TrainingSetFromDemoDir(const std::string& dir, const DemoDirOptions& options,
                                                           DemoDirSummary* summary) {
  DemoDirSummary local;
  DemoDirSummary& sum = summary != nullptr ? *summary : local;
  const std::filesystem::path root(dir);
  absl::StatusOr<std::vector<Row>> rows = ReadRows(root / "grasps.csv", options, &sum.skipped);
  if (!rows.ok()) return rows.status();
  sum.rows = rows->size();
  const bool with_success = rows->front().success >= 0;

  // Rows grouped by cloud (first appearance order), features + metrics by the core.
  std::vector<std::string> order;
  std::map<std::string, std::vector<int>> by_cloud;
  for (int i = 0; i < static_cast<int>(rows->size()); ++i) {
    auto [it, inserted] = by_cloud.try_emplace((*rows)[i].cloud);
    if (inserted) order.push_back((*rows)[i].cloud);
    it->second.push_back(i);
  }
  sum.clouds = order.size();
  const int D = static_cast<int>(grasp::FeatureNames().size());
  const int M = static_cast<int>(grasp::QualityMetricNames().size());
  models::TrainingSet data;
  data.features.resize(static_cast<Eigen::Index>(rows->size()), D);
  data.task_labels.resize(static_cast<Eigen::Index>(rows->size()));
  if (with_success) {
    data.metrics.resize(static_cast<Eigen::Index>(rows->size()), M);
    data.success_labels.resize(static_cast<Eigen::Index>(rows->size()));
  }
  const grasp::GripperSpec spec;
  grasp::PlanOptions plan;
  plan.preprocess.remove_table_plane = options.remove_table_plane;
  plan.preprocess.seed = options.seed;
  plan.features.seed = options.seed;
  plan.compute_features = true;
  plan.compute_metrics = with_success;
  Eigen::Index out_row = 0;
  for (const std::string& name : order) {
    const std::filesystem::path path = std::filesystem::path(name).is_absolute() ? std::filesystem::path(name) : root / name;
    absl::StatusOr<grasp::PointCloud> cloud = grasp::ReadCloudFile(path.string());
    if (!cloud.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("line ", (*rows)[by_cloud[name].front()].line, ": ",
                                                     cloud.status().message()));
    }
    std::vector<grasp::Grasp> grasps;
    for (int i : by_cloud[name]) grasps.push_back((*rows)[i].grasp);
    absl::StatusOr<grasp::EvaluateResult> result =
        grasp::EvaluateGrasps(*cloud, grasp::Scene{}, spec, grasps, plan);
    if (!result.ok()) return absl::InvalidArgumentError(absl::StrCat(path.string(), ": ", result.status().message()));
    for (std::size_t j = 0; j < grasps.size(); ++j, ++out_row) {
      const Row& r = (*rows)[by_cloud[name][j]];
      sum.colliding += result->reasons[j] != grasp::RejectReason::kOk;
      data.features.row(out_row) = result->features.row(static_cast<Eigen::Index>(j));
      data.task_labels[out_row] = r.label;
      if (with_success) {
        data.metrics.row(out_row) = result->metrics.row(static_cast<Eigen::Index>(j));
        data.success_labels[out_row] = r.success;
      }
    }
  }
  data.feature_names = grasp::FeatureNames();
  for (const std::string& f : data.feature_names) data.histogram_mask.push_back(grasp::IsHistogramFeature(f));
  if (with_success) data.metric_names = grasp::QualityMetricNames();
  return data;
}

}  // namespace graspd::client
