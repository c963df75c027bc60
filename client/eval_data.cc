#include "client/eval_data.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "grasp/features/feature_extractor.h"

namespace graspd::client {
namespace {

absl::StatusOr<nlohmann::json> ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return absl::InvalidArgumentError(absl::StrCat(path, ": not valid JSON"));
  return j;
}

absl::Status ReadGraspTable(const std::string& path, const std::map<std::string, int>& object_index,
                            EvalGraspTable* out) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::string line;
  if (!std::getline(in, line)) return absl::InvalidArgumentError(absl::StrCat(path, ": empty"));
  const std::vector<std::string> header = absl::StrSplit(line, ',');
  int object_col = -1, success_col = -1;
  std::vector<int> feature_cols, metric_cols;
  std::vector<std::pair<std::string, int>> task_cols;
  for (int c = 0; c < static_cast<int>(header.size()); ++c) {
    const std::string& h = header[c];
    if (h == "object") object_col = c;
    if (h == "success") success_col = c;
    if (absl::StartsWith(h, "f_")) {
      feature_cols.push_back(c);
      out->feature_names.push_back(h.substr(2));
      out->histogram_mask.push_back(grasp::IsHistogramFeature(h.substr(2)));
    }
    if (absl::StartsWith(h, "m_")) {
      metric_cols.push_back(c);
      out->metric_names.push_back(h.substr(2));
    }
    if (absl::StartsWith(h, "label_")) task_cols.emplace_back(h.substr(6), c);
  }
  if (object_col < 0 || success_col < 0 || feature_cols.empty() || metric_cols.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": header lacks object, success, f_* or m_* columns (not a gen-data grasps.csv)"));
  }
  std::vector<std::vector<std::string>> rows;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    std::vector<std::string> cells = absl::StrSplit(line, ',');
    if (cells.size() != header.size()) {
      return absl::InvalidArgumentError(absl::StrCat(path, " line ", line_number, ": ", cells.size(), " cells, header has ",
                                                     header.size()));
    }
    rows.push_back(std::move(cells));
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  out->features.resize(n, static_cast<Eigen::Index>(feature_cols.size()));
  out->metrics.resize(n, static_cast<Eigen::Index>(metric_cols.size()));
  out->success.resize(n);
  out->object.resize(n);
  for (const auto& [task, col] : task_cols) out->task_labels[task] = Eigen::VectorXi::Constant(n, -1);
  auto number = [&](Eigen::Index r, int c, double* v) -> absl::Status {
    if (absl::SimpleAtod(rows[r][c], v) && std::isfinite(*v)) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(path, " line ", r + 2, " column ", c + 1, " (", header[c],
                                                   "): '", rows[r][c], "' is not a finite number"));
  };
  for (Eigen::Index r = 0; r < n; ++r) {
    const auto it = object_index.find(rows[r][object_col]);
    if (it == object_index.end()) {
      return absl::InvalidArgumentError(absl::StrCat(path, " line ", r + 2, ": object '", rows[r][object_col],
                                                     "' is not in the manifest"));
    }
    out->object[r] = it->second;
    double v = 0;
    if (absl::Status s = number(r, success_col, &v); !s.ok()) return s;
    out->success[r] = v > 0.5 ? 1 : 0;
    for (std::size_t j = 0; j < feature_cols.size(); ++j) {
      if (absl::Status s = number(r, feature_cols[j], &out->features(r, static_cast<Eigen::Index>(j))); !s.ok()) return s;
    }
    for (std::size_t j = 0; j < metric_cols.size(); ++j) {
      if (absl::Status s = number(r, metric_cols[j], &out->metrics(r, static_cast<Eigen::Index>(j))); !s.ok()) return s;
    }
    for (const auto& [task, col] : task_cols) {
      if (rows[r][col].empty()) continue;  // the task does not apply to this object
      if (absl::Status s = number(r, col, &v); !s.ok()) return s;
      out->task_labels[task][r] = v > 0.5 ? 1 : 0;
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<EvalDataset> ReadEvalDataset(const std::string& dir) {
  const std::filesystem::path root = std::filesystem::absolute(dir);
  absl::StatusOr<nlohmann::json> manifest = ReadJson((root / "manifest.json").string());
  if (!manifest.ok()) return manifest.status();
  EvalDataset data;
  data.dir = root.string();
  try {
    data.seed = manifest->at("seed").get<std::uint64_t>();
    data.success_threshold = manifest->at("options").value("success_threshold", 0.5);
    std::map<std::string, int> index;
    for (const nlohmann::json& o : manifest->at("objects")) {
      EvalObject object;
      object.name = o.at("name").get<std::string>();
      object.object_class = o.at("class").get<std::string>();
      object.seed = o.at("seed").get<std::uint64_t>();
      object.mesh_path = (root / o.at("mesh").get<std::string>()).string();
      for (const nlohmann::json& v : o.at("views")) {
        object.views.push_back({v.at("view").get<int>(), (root / v.at("cloud").get<std::string>()).string()});
      }
      index[object.name] = static_cast<int>(data.objects.size());
      data.objects.push_back(std::move(object));
    }
    if (absl::Status s = ReadGraspTable((root / "grasps.csv").string(), index, &data.grasps); !s.ok()) return s;
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat((root / "manifest.json").string(), ": ", e.what()));
  }
  return data;
}

absl::StatusOr<std::vector<std::uint64_t>> ReadManifestObjectSeeds(const std::string& path) {
  absl::StatusOr<nlohmann::json> manifest = ReadJson(path);
  if (!manifest.ok()) return manifest.status();
  std::vector<std::uint64_t> seeds;
  try {
    for (const nlohmann::json& o : manifest->at("objects")) seeds.push_back(o.at("seed").get<std::uint64_t>());
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
  return seeds;
}

}  // namespace graspd::client
