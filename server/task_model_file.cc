#include "server/task_model_file.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "absl/strings/str_cat.h"

namespace graspd::server {
namespace {

using google::protobuf::RepeatedField;

// Largest dimension accepted from a file (guards the allocations below against hostile sizes).
constexpr std::uint64_t kMaxEntries = std::uint64_t{1} << 31;

void ToProto(const Eigen::MatrixXd& M, grasp::v1::DenseMatrix* out) {
  out->set_rows(static_cast<std::uint32_t>(M.rows()));
  out->set_cols(static_cast<std::uint32_t>(M.cols()));
  out->mutable_data()->Reserve(static_cast<int>(M.size()));
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    for (Eigen::Index c = 0; c < M.cols(); ++c) out->add_data(M(r, c));
  }
}

void ToProto(const Eigen::VectorXd& v, RepeatedField<double>* out) {
  out->Reserve(static_cast<int>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out->Add(v[i]);
}

absl::StatusOr<Eigen::MatrixXd> FromProto(const grasp::v1::DenseMatrix& m, const char* name) {
  const std::uint64_t entries = std::uint64_t{m.rows()} * m.cols();
  if (entries > kMaxEntries || entries != static_cast<std::uint64_t>(m.data_size())) {
    return absl::InvalidArgumentError(absl::StrCat(name, " is ", m.rows(), " x ", m.cols(), " but holds ",
                                                   m.data_size(), " values"));
  }
  Eigen::MatrixXd M(static_cast<Eigen::Index>(m.rows()), static_cast<Eigen::Index>(m.cols()));
  int k = 0;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    for (Eigen::Index c = 0; c < M.cols(); ++c) M(r, c) = m.data(k++);
  }
  return M;
}

Eigen::VectorXd FromProto(const RepeatedField<double>& v) {
  Eigen::VectorXd out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v.Get(i);
  return out;
}

}  // namespace

grasp::v1::TaskModel TaskModelToProto(const models::TrainedTaskModel& m) {
  grasp::v1::TaskModel p;
  p.set_format_version(static_cast<std::uint32_t>(m.format_version));
  p.set_task(m.task);
  p.set_gripper(m.gripper);
  p.set_created_time(m.created_time);
  p.set_data_hash(m.data_hash);
  for (const auto& [k, v] : m.training_options) (*p.mutable_training_options())[k] = v;
  for (const auto& [k, v] : m.training_metrics) (*p.mutable_training_metrics())[k] = v;

  grasp::v1::TaskModelFeatures* f = p.mutable_features();
  for (const std::string& name : m.feature_names) f->add_names(name);
  for (bool b : m.histogram_mask) f->add_histogram_mask(b);
  ToProto(m.feature_mean, f->mutable_mean());
  ToProto(m.feature_sd, f->mutable_sd());
  ToProto(m.metric_diagonal, f->mutable_lmnn_diagonal());
  f->set_knn_k(static_cast<std::uint32_t>(m.knn_k));
  f->set_knn_min_positive(static_cast<std::uint32_t>(std::max(0, m.knn_min_positive)));
  ToProto(m.demonstrations, f->mutable_demonstrations());
  for (Eigen::Index i = 0; i < m.demonstration_labels.size(); ++i) f->add_demonstration_labels(m.demonstration_labels[i]);
  ToProto(m.kde_bandwidths, f->mutable_kde_bandwidths());
  f->set_kde_k(static_cast<std::uint32_t>(m.kde_k));
  f->set_kde_cv_factor(m.kde_cv_factor);
  ToProto(m.fpfh_codebook, f->mutable_fpfh_codebook());

  if (m.has_gp()) {
    grasp::v1::TaskModelGp* g = p.mutable_gp();
    for (const std::string& name : m.metric_names) g->add_metric_names(name);
    for (int s : m.selected_metrics) g->add_selected_metrics(static_cast<std::uint32_t>(s));
    ToProto(m.pca_mean, g->mutable_pca_mean());
    ToProto(m.pca_scale, g->mutable_pca_scale());
    ToProto(m.pca_components, g->mutable_pca_components());
    ToProto(m.gp_length_scales, g->mutable_length_scales());
    g->set_signal_sd(m.gp_signal_sd);
    ToProto(m.gp_inputs, g->mutable_inputs());
    ToProto(m.gp_labels, g->mutable_labels());
    ToProto(m.gp_grad_log_lik, g->mutable_grad_log_lik());
    ToProto(m.gp_sqrt_w, g->mutable_sqrt_w());
    grasp::v1::LowerTriangularMatrix* L = g->mutable_cholesky();
    const Eigen::Index n = m.gp_cholesky.rows();
    L->set_size(static_cast<std::uint32_t>(n));
    L->mutable_data()->Reserve(static_cast<int>(n * (n + 1) / 2));
    for (Eigen::Index r = 0; r < n; ++r) {
      for (Eigen::Index c = 0; c <= r; ++c) L->add_data(m.gp_cholesky(r, c));
    }
  } else {
    // Metric names are kept even without a GP (they document the metric columns).
    for (const std::string& name : m.metric_names) p.mutable_gp()->add_metric_names(name);
  }
  if (m.has_ranker()) {
    ToProto(m.rank_mean, p.mutable_ranker()->mutable_mean());
    ToProto(m.rank_scale, p.mutable_ranker()->mutable_scale());
    ToProto(m.rank_weights, p.mutable_ranker()->mutable_weights());
    p.mutable_ranker()->set_kde_weight(m.rank_kde_weight);
    if (m.rank_quadratic) {
      p.mutable_ranker()->set_quadratic(true);
      p.mutable_ranker()->set_clip(m.rank_clip);
    }
  }
  return p;
}

absl::StatusOr<models::TrainedTaskModel> TaskModelFromProto(const grasp::v1::TaskModel& p) {
  if (p.format_version() != static_cast<std::uint32_t>(models::kTaskModelFormatVersion)) {
    return absl::InvalidArgumentError(absl::StrCat("format_version ", p.format_version(), ", this build reads ",
                                                   models::kTaskModelFormatVersion));
  }
  models::TrainedTaskModel m;
  m.format_version = static_cast<int>(p.format_version());
  m.task = p.task();
  m.gripper = p.gripper();
  m.created_time = p.created_time();
  m.data_hash = p.data_hash();
  m.training_options.insert(p.training_options().begin(), p.training_options().end());
  m.training_metrics.insert(p.training_metrics().begin(), p.training_metrics().end());

  const grasp::v1::TaskModelFeatures& f = p.features();
  m.feature_names.assign(f.names().begin(), f.names().end());
  m.histogram_mask.assign(f.histogram_mask().begin(), f.histogram_mask().end());
  m.feature_mean = FromProto(f.mean());
  m.feature_sd = FromProto(f.sd());
  m.metric_diagonal = FromProto(f.lmnn_diagonal());
  if (f.knn_k() > 1000 || f.kde_k() > 1000) {
    return absl::InvalidArgumentError(absl::StrCat("knn_k ", f.knn_k(), " / kde_k ", f.kde_k(), " out of range"));
  }
  m.knn_k = static_cast<int>(f.knn_k());
  if (f.knn_min_positive() > f.knn_k()) {
    return absl::InvalidArgumentError(
        absl::StrCat("knn_min_positive ", f.knn_min_positive(), " exceeds knn_k ", f.knn_k()));
  }
  m.knn_min_positive = static_cast<int>(f.knn_min_positive());
  absl::StatusOr<Eigen::MatrixXd> demos = FromProto(f.demonstrations(), "demonstrations");
  if (!demos.ok()) return demos.status();
  m.demonstrations = *std::move(demos);
  m.demonstration_labels.resize(f.demonstration_labels_size());
  for (int i = 0; i < f.demonstration_labels_size(); ++i) m.demonstration_labels[i] = f.demonstration_labels(i);
  m.kde_bandwidths = FromProto(f.kde_bandwidths());
  m.kde_k = static_cast<int>(f.kde_k());
  m.kde_cv_factor = f.kde_cv_factor();
  absl::StatusOr<Eigen::MatrixXd> codebook = FromProto(f.fpfh_codebook(), "fpfh_codebook");
  if (!codebook.ok()) return codebook.status();
  m.fpfh_codebook = *std::move(codebook);

  const grasp::v1::TaskModelGp& g = p.gp();
  m.metric_names.assign(g.metric_names().begin(), g.metric_names().end());
  if (g.inputs().rows() > 0) {
    for (std::uint32_t s : g.selected_metrics()) {
      if (s > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
        return absl::InvalidArgumentError(absl::StrCat("selected metric index ", s, " out of range"));
      }
      m.selected_metrics.push_back(static_cast<int>(s));
    }
    m.pca_mean = FromProto(g.pca_mean());
    m.pca_scale = FromProto(g.pca_scale());
    absl::StatusOr<Eigen::MatrixXd> components = FromProto(g.pca_components(), "pca_components");
    if (!components.ok()) return components.status();
    m.pca_components = *std::move(components);
    m.gp_length_scales = FromProto(g.length_scales());
    m.gp_signal_sd = g.signal_sd();
    absl::StatusOr<Eigen::MatrixXd> inputs = FromProto(g.inputs(), "gp inputs");
    if (!inputs.ok()) return inputs.status();
    m.gp_inputs = *std::move(inputs);
    m.gp_labels = FromProto(g.labels());
    m.gp_grad_log_lik = FromProto(g.grad_log_lik());
    m.gp_sqrt_w = FromProto(g.sqrt_w());
    const std::uint64_t n = g.cholesky().size();
    if (n > 100000 || n * (n + 1) / 2 != static_cast<std::uint64_t>(g.cholesky().data_size())) {
      return absl::InvalidArgumentError(absl::StrCat("gp cholesky of size ", n, " holds ", g.cholesky().data_size(),
                                                     " values, expected n (n + 1) / 2"));
    }
    m.gp_cholesky = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    int k = 0;
    for (Eigen::Index r = 0; r < static_cast<Eigen::Index>(n); ++r) {
      for (Eigen::Index c = 0; c <= r; ++c) m.gp_cholesky(r, c) = g.cholesky().data(k++);
    }
  }
  // Sizes are checked against metric_names by TaskPredictor::Create.
  m.rank_mean = FromProto(p.ranker().mean());
  m.rank_scale = FromProto(p.ranker().scale());
  m.rank_weights = FromProto(p.ranker().weights());
  m.rank_kde_weight = p.ranker().has_kde_weight() ? p.ranker().kde_weight() : 0.5;  // absent: plain Borda
  m.rank_quadratic = p.ranker().quadratic();  // absent: the linear form (files written before the field)
  m.rank_clip = p.ranker().clip();
  return m;
}

absl::Status SaveTaskModel(const models::TrainedTaskModel& model, const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target(path);
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      return absl::PermissionDeniedError(
          absl::StrCat(path, ": cannot create directory ", target.parent_path().string(), ": ", ec.message()));
    }
  }
  // Deterministic serialization (map fields in key order), so the same model gives the same
  // bytes and scripts/make-models.sh regenerates models/zoo bit for bit.
  std::string bytes;
  {
    const grasp::v1::TaskModel proto = TaskModelToProto(model);
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    if (!proto.SerializeToCodedStream(&coded)) {
      return absl::InternalError(absl::StrCat(path, ": cannot serialize the model"));
    }
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::PermissionDeniedError(absl::StrCat(tmp, ": cannot open for writing"));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return absl::InternalError(absl::StrCat(tmp, ": write failed"));
  }
  fs::rename(tmp, target, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot rename ", tmp, " to ", path, ": ", ec.message()));
  return absl::OkStatus();
}

absl::StatusOr<models::TrainedTaskModel> LoadTaskModel(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  grasp::v1::TaskModel proto;
  if (!proto.ParseFromString(buffer.str())) {
    return absl::DataLossError(absl::StrCat(path, ": not a valid grasp.v1.TaskModel protobuf"));
  }
  absl::StatusOr<models::TrainedTaskModel> model = TaskModelFromProto(proto);
  if (!model.ok()) {
    return absl::Status(model.status().code(), absl::StrCat(path, ": ", model.status().message()));
  }
  return model;
}

}  // namespace graspd::server
