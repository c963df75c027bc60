#include "grasp/features/fpfh_codebook.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "grasp/cloud/kdtree.h"
#include "grasp/features/codebook_shapes.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/features/feature_layout.h"
#include "grasp/features/fpfh.h"

namespace grasp {
namespace {

// Squared distances of every row of X to every row of C: D = |x|^2 - 2 X C^T + |c|^2.
Eigen::MatrixXd SquaredDistances(const Eigen::MatrixXd& X, const Eigen::MatrixXd& C) {
  Eigen::MatrixXd D = -2.0 * X * C.transpose();
  D.colwise() += X.rowwise().squaredNorm();
  D.rowwise() += C.rowwise().squaredNorm().transpose();
  return D;
}

// Appends the FPFH of `indices` to `rows`.
void AppendDescriptors(FpfhCache* cache, const std::vector<std::uint32_t>& indices, std::vector<float>* rows) {
  for (std::uint32_t i : indices) {
    const float* d = cache->Fpfh(i);
    rows->insert(rows->end(), d, d + kFpfhSize);
  }
}

Eigen::MatrixXd ToMatrix(const std::vector<float>& rows) {
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size() / kFpfhSize);
  Eigen::MatrixXd X(n, kFpfhSize);
  for (Eigen::Index r = 0; r < n; ++r)
    for (int c = 0; c < kFpfhSize; ++c) X(r, c) = rows[static_cast<std::size_t>(r) * kFpfhSize + c];
  return X;
}

// Up to `count` of 0..n-1 chosen with `rng` (all of them, in order, when n <= count).
std::vector<std::uint32_t> Choose(std::size_t n, std::size_t count, std::mt19937_64* rng) {
  std::vector<std::uint32_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0u);
  if (n <= count) return idx;
  // Partial Fisher-Yates: the first `count` entries become a uniform sample.
  for (std::size_t i = 0; i < count; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, n - 1);
    std::swap(idx[i], idx[pick(*rng)]);
  }
  idx.resize(count);
  std::sort(idx.begin(), idx.end());
  return idx;
}

FpfhCodebook BuildDefaultCodebook() {
  constexpr double kSpacing = 0.003, kNoise = 0.0003;
  const FpfhParams params;  // radius 15 mm, 12 neighbours: the FeatureOptions defaults
  std::vector<shapes::SurfaceSamples> samples = {
      shapes::SampleSphere(0.04, kSpacing),
      shapes::SampleCylinder(0.03, 0.12, kSpacing, /*closed=*/true),
      shapes::SampleBox({0.06, 0.04, 0.10}, kSpacing),
      shapes::SampleCup(0.04, 0.10, 0.004, kSpacing),
      shapes::SampleTorus(0.03, 0.008, kSpacing),
      shapes::SamplePlane(0.10, kSpacing),
  };
  std::vector<float> rows;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    shapes::AddNoise(&samples[k], kNoise, /*seed=*/100 + k);
    KdTree tree(&samples[k].points);
    FpfhCache cache(samples[k].points, samples[k].normals, tree, params);
    std::vector<std::uint32_t> all(samples[k].points.size());
    std::iota(all.begin(), all.end(), 0u);
    AppendDescriptors(&cache, all, &rows);
  }
  const Eigen::MatrixXd X = ToMatrix(rows);
  std::mt19937_64 rng(2);
  const std::vector<std::uint32_t> keep = Choose(static_cast<std::size_t>(X.rows()), 4000, &rng);
  Eigen::MatrixXd sample(static_cast<Eigen::Index>(keep.size()), kFpfhSize);
  for (std::size_t r = 0; r < keep.size(); ++r) sample.row(static_cast<Eigen::Index>(r)) = X.row(keep[r]);
  FpfhCodebook codebook;
  codebook.words = KMeans(sample, layout::kFpfhWords, /*seed=*/1);
  return codebook;
}

}  // namespace

Eigen::MatrixXd KMeans(const Eigen::MatrixXd& data, int k, std::uint64_t seed, int max_iterations) {
  const Eigen::Index n = data.rows();
  Eigen::MatrixXd centres(k, data.cols());
  std::mt19937_64 rng(seed);
  // k-means++: first centre uniform, then each next with probability proportional to D(x)^2.
  std::uniform_int_distribution<Eigen::Index> first(0, n - 1);
  centres.row(0) = data.row(first(rng));
  Eigen::VectorXd d2 = (data.rowwise() - centres.row(0)).rowwise().squaredNorm();
  for (int c = 1; c < k; ++c) {
    const double total = d2.sum();
    Eigen::Index chosen = 0;
    if (total > 0.0) {
      std::uniform_real_distribution<double> u(0.0, total);
      double target = u(rng), acc = 0.0;
      chosen = n - 1;
      for (Eigen::Index i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc >= target) {
          chosen = i;
          break;
        }
      }
    } else {
      chosen = first(rng);
    }
    centres.row(c) = data.row(chosen);
    d2 = d2.cwiseMin((data.rowwise() - centres.row(c)).rowwise().squaredNorm());
  }
  // Lloyd iterations.
  std::vector<int> assign(static_cast<std::size_t>(n), -1);
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::MatrixXd D = SquaredDistances(data, centres);
    bool changed = false;
    Eigen::VectorXd best(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index j = 0;
      best[i] = D.row(i).minCoeff(&j);
      if (assign[i] != static_cast<int>(j)) {
        assign[i] = static_cast<int>(j);
        changed = true;
      }
    }
    if (!changed) break;
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(k, data.cols());
    std::vector<int> counts(static_cast<std::size_t>(k), 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      sums.row(assign[i]) += data.row(i);
      ++counts[assign[i]];
    }
    for (int c = 0; c < k; ++c) {
      if (counts[c] > 0) {
        centres.row(c) = sums.row(c) / counts[c];
      } else {
        // Re-seed an empty cluster with the worst-fitted point.
        Eigen::Index far = 0;
        best.maxCoeff(&far);
        centres.row(c) = data.row(far);
        best[far] = 0.0;
      }
    }
  }
  return centres;
}

int NearestWord(const Eigen::MatrixXd& words, const float* descriptor) {
  int best = 0;
  double best_d2 = std::numeric_limits<double>::max();
  for (Eigen::Index w = 0; w < words.rows(); ++w) {
    double d2 = 0.0;
    for (int b = 0; b < kFpfhSize; ++b) {
      const double diff = words(w, b) - descriptor[b];
      d2 += diff * diff;
    }
    if (d2 < best_d2) {
      best_d2 = d2;
      best = static_cast<int>(w);
    }
  }
  return best;
}

WordIndex::WordIndex(const Eigen::MatrixXd& words)
    : num_words_(static_cast<int>(words.rows())), dim_(static_cast<int>(words.cols())) {
  data_.resize(static_cast<std::size_t>(num_words_) * dim_);
  for (int w = 0; w < num_words_; ++w)
    for (int b = 0; b < dim_; ++b) data_[static_cast<std::size_t>(w) * dim_ + b] = static_cast<float>(words(w, b));
}

int WordIndex::Nearest(const float* descriptor) const {
  int best = 0;
  float best_d2 = std::numeric_limits<float>::max();
  for (int w = 0; w < num_words_; ++w) {
    const float* word = data_.data() + static_cast<std::size_t>(w) * dim_;
    float d2 = 0.0f;
    for (int b = 0; b < dim_; ++b) {
      const float diff = word[b] - descriptor[b];
      d2 += diff * diff;
    }
    if (d2 < best_d2) {
      best_d2 = d2;
      best = w;
    }
  }
  return best;
}

FpfhCodebook FpfhCodebook::Default() {
  static const FpfhCodebook* const kDefault = new FpfhCodebook(BuildDefaultCodebook());
  return *kDefault;
}

absl::StatusOr<FpfhCodebook> BuildFpfhCodebook(const std::vector<const PreparedCloud*>& clouds, int num_words,
                                               std::uint64_t seed, const FeatureOptions& options,
                                               int max_descriptors_per_cloud) {
  if (clouds.empty()) return absl::InvalidArgumentError("BuildFpfhCodebook: no clouds");
  if (num_words <= 0) return absl::InvalidArgumentError(absl::StrCat("BuildFpfhCodebook: num_words must be > 0, got ", num_words));
  if (max_descriptors_per_cloud <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("BuildFpfhCodebook: max_descriptors_per_cloud must be > 0, got ", max_descriptors_per_cloud));
  }
  FpfhParams params;
  params.radius_m = static_cast<float>(options.fpfh_radius_m);
  params.max_neighbours = options.fpfh_max_neighbours;
  std::mt19937_64 rng(seed);
  std::vector<float> rows;
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const PreparedCloud* cloud = clouds[c];
    if (cloud == nullptr || !cloud->tree || !cloud->cloud.has_normals() || cloud->cloud.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("BuildFpfhCodebook: cloud ", c, " is null, empty, or has no normals or kd-tree"));
    }
    FpfhCache cache(cloud->cloud.points, cloud->cloud.normals, *cloud->tree, params);
    AppendDescriptors(&cache, Choose(cloud->cloud.size(), static_cast<std::size_t>(max_descriptors_per_cloud), &rng),
                      &rows);
  }
  const Eigen::MatrixXd X = ToMatrix(rows);
  if (X.rows() < num_words) {
    return absl::InvalidArgumentError(
        absl::StrCat("BuildFpfhCodebook: ", X.rows(), " descriptors are fewer than num_words = ", num_words));
  }
  FpfhCodebook codebook;
  codebook.words = KMeans(X, num_words, seed);
  return codebook;
}

}  // namespace grasp
