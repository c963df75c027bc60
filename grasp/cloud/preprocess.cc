// Preprocess (DESIGN.md request path step 2): one pass that every later stage reuses.
//   1. drop non-finite points;
//   2. crop to the workspace box;
//   3. optional table-plane removal: RANSAC with our own seeded sampling driving PCL's plane
//      model (PCL's own SAC classes seed a private generator we cannot set), plus the points on
//      the far side of the plane from the viewpoint (nothing under the support is graspable);
//      optionally a hysteresis band that keeps flat objects' points near the table (table_band.h);
//   4. voxel grid: one point per occupied leaf at the centroid of its points (colour and input
//      normals averaged). Written here rather than pcl::VoxelGrid because PCL's filter silently
//      returns the input unchanged when the leaf count overflows an int (a single far outlier
//      in a client's cloud triggers it) and it would drop our per-point normals/colour layout;
//   5. kd-tree over the kept points (the one tree every stage shares);
//   6. normals: PCA of the k nearest neighbours, oriented toward the viewpoint;
//   7. object frame O: PCA of all kept points, with extents.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include "absl/strings/str_cat.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/cloud/table_band.h"
#include "grasp/parallel_for.h"

namespace grasp {
namespace {

std::string Vec(const Eigen::Vector3d& v) { return absl::StrCat("(", v.x(), ", ", v.y(), ", ", v.z(), ")"); }

absl::Status ValidateOptions(const PreprocessOptions& o) {
  if (!std::isfinite(o.voxel_size_m)) {
    return absl::InvalidArgumentError(absl::StrCat("preprocess.voxel_size_m must be finite, got ", o.voxel_size_m));
  }
  if (o.num_threads < 0 || o.num_threads > 64) {
    return absl::InvalidArgumentError(absl::StrCat("preprocess.num_threads must be in [0, 64], got ", o.num_threads));
  }
  if (o.normal_neighbours < 3 || o.normal_neighbours > 1000) {
    return absl::InvalidArgumentError(
        absl::StrCat("preprocess.normal_neighbours must be in [3, 1000], got ", o.normal_neighbours));
  }
  if (o.remove_table_plane) {
    if (!std::isfinite(o.plane_distance_threshold_m) || o.plane_distance_threshold_m <= 0.0) {
      return absl::InvalidArgumentError(absl::StrCat("preprocess.plane_distance_threshold_m must be > 0, got ",
                                                     o.plane_distance_threshold_m));
    }
    if (absl::Status s = ValidatePlaneWeakQuantile(o.plane_weak_quantile, "preprocess.plane_weak_quantile"); !s.ok()) {
      return s;
    }
    if (o.plane_weak_quantile > 0.0 && !(o.plane_grow_radius_m > 0.0 && o.plane_grow_radius_m <= 0.1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("preprocess.plane_grow_radius_m must be in (0, 0.1] m, got ", o.plane_grow_radius_m));
    }
    if (o.plane_max_iterations < 1 || o.plane_max_iterations > 1000000) {
      return absl::InvalidArgumentError(absl::StrCat("preprocess.plane_max_iterations must be in [1, 1e6], got ",
                                                     o.plane_max_iterations));
    }
  }
  const Workspace& w = o.workspace;
  if (w.enabled) {
    if (!w.min.allFinite() || !w.max.allFinite() || (w.min.array() > w.max.array()).any()) {
      return absl::InvalidArgumentError(
          absl::StrCat("workspace must be finite with min <= max, got min ", Vec(w.min), " max ", Vec(w.max)));
    }
  }
  return absl::OkStatus();
}

/// Working copy of the per-point data while filtering.
struct Points {
  std::vector<Eigen::Vector3f> p;
  std::vector<Eigen::Vector3f> n;                  // only when input normals are used
  std::vector<std::array<std::uint8_t, 3>> rgb;    // only when the input has colour
  std::size_t size() const { return p.size(); }
  void Keep(const std::vector<char>& keep) {
    std::size_t j = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!keep[i]) continue;
      p[j] = p[i];
      if (!n.empty()) n[j] = n[i];
      if (!rgb.empty()) rgb[j] = rgb[i];
      ++j;
    }
    p.resize(j);
    if (!n.empty()) n.resize(j);
    if (!rgb.empty()) rgb.resize(j);
  }
};

/// RANSAC for the dominant plane (step 3). Hypotheses from three points drawn with
/// std::mt19937_64(seed); each is scored on a fixed random subsample of at most 4000 points;
/// the loop stops after max_iterations or once k = log(1 - 0.99) / log(1 - w^3) iterations have
/// run, w being the best inlier ratio so far (the usual adaptive bound). The winner is refined
/// by PCL's least-squares fit on all its inliers. Returns false if no plane was found.
bool FitDominantPlane(const std::vector<Eigen::Vector3f>& points, const PreprocessOptions& options,
                      Eigen::Vector4f* plane) {
  const std::size_t n = points.size();
  if (n < 3) return false;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(n);
  for (std::size_t i = 0; i < n; ++i) (*cloud)[i].getVector3fMap() = points[i];
  pcl::SampleConsensusModelPlane<pcl::PointXYZ> model(cloud);

  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  // Scoring subsample (with replacement; deterministic for the seed).
  constexpr std::size_t kScoreSamples = 4000;
  pcl::Indices score_indices;
  if (n <= kScoreSamples) {
    score_indices.resize(n);
    std::iota(score_indices.begin(), score_indices.end(), 0);
  } else {
    score_indices.resize(kScoreSamples);
    for (auto& i : score_indices) i = static_cast<pcl::index_t>(pick(rng));
  }
  const float threshold = static_cast<float>(options.plane_distance_threshold_m);

  Eigen::VectorXf best;
  std::size_t best_count = 0;
  double needed_iterations = options.plane_max_iterations;
  for (int it = 0; it < options.plane_max_iterations && it < needed_iterations; ++it) {
    const pcl::Indices sample{static_cast<pcl::index_t>(pick(rng)), static_cast<pcl::index_t>(pick(rng)),
                              static_cast<pcl::index_t>(pick(rng))};
    Eigen::VectorXf coeffs;
    if (!model.computeModelCoefficients(sample, coeffs)) continue;  // repeated or collinear points
    // c = #{ i in score set : |a x_i + b y_i + c z_i + d| <= threshold }   (coeffs has unit normal)
    std::size_t count = 0;
    for (pcl::index_t i : score_indices) {
      const Eigen::Vector3f& p = points[static_cast<std::size_t>(i)];
      if (std::abs(coeffs.head<3>().dot(p) + coeffs[3]) <= threshold) ++count;
    }
    if (count > best_count) {
      best_count = count;
      best = coeffs;
      // k = log(1 - p) / log(1 - w^3), p = 0.99
      const double w = static_cast<double>(count) / static_cast<double>(score_indices.size());
      const double w3 = w * w * w;
      needed_iterations = w3 >= 1.0 ? 1.0 : std::log(0.01) / std::log(1.0 - std::max(w3, 1e-12));
    }
  }
  if (best_count < 3) return false;
  pcl::Indices inliers;
  model.selectWithinDistance(best, threshold, inliers);
  if (inliers.size() < 3) return false;
  Eigen::VectorXf refined;
  model.optimizeModelCoefficients(inliers, best, refined);
  if (refined.size() != 4 || !refined.allFinite()) refined = best;
  *plane = refined.head<4>();
  return true;
}

/// Voxel grid (step 4). Leaf index l = floor((p - p_min) / leaf) per axis, packed into 21 bits
/// each; points sorted by packed key so the output order is deterministic.
absl::Status VoxelDownsample(double leaf, Points* pts) {
  const std::size_t n = pts->size();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector3d hi = -lo;
  for (const auto& p : pts->p) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  constexpr double kMaxCells = static_cast<double>(1 << 21);
  const Eigen::Vector3d cells = (hi - lo) / leaf;
  if ((cells.array() >= kMaxCells - 1).any()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud extent ", Vec(hi - lo), " m is too large for voxel size ",
                                                   leaf, " m (at most 2^21 voxels per axis)"));
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d l = ((pts->p[i].cast<double>() - lo) / leaf).array().floor();
    const auto ix = static_cast<std::uint64_t>(l.x()), iy = static_cast<std::uint64_t>(l.y()),
               iz = static_cast<std::uint64_t>(l.z());
    keyed[i] = {ix | (iy << 21) | (iz << 42), static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  Points out;
  const bool has_n = !pts->n.empty(), has_rgb = !pts->rgb.empty();
  for (std::size_t a = 0; a < n;) {
    std::size_t b = a;
    Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_n = Eigen::Vector3d::Zero(), sum_c = Eigen::Vector3d::Zero();
    for (; b < n && keyed[b].first == keyed[a].first; ++b) {
      const std::uint32_t i = keyed[b].second;
      sum_p += pts->p[i].cast<double>();
      if (has_n) sum_n += pts->n[i].cast<double>();
      if (has_rgb) sum_c += Eigen::Vector3d(pts->rgb[i][0], pts->rgb[i][1], pts->rgb[i][2]);
    }
    const double m = static_cast<double>(b - a);
    out.p.push_back((sum_p / m).cast<float>());
    if (has_n) {
      // A leaf whose normals cancel keeps its first normal.
      const double len = sum_n.norm();
      out.n.push_back(len > 1e-9 ? (sum_n / len).cast<float>() : pts->n[keyed[a].second]);
    }
    if (has_rgb) {
      const Eigen::Vector3d c = (sum_c / m).array().round();
      out.rgb.push_back({static_cast<std::uint8_t>(c.x()), static_cast<std::uint8_t>(c.y()),
                         static_cast<std::uint8_t>(c.z())});
    }
    a = b;
  }
  *pts = std::move(out);
  return absl::OkStatus();
}

/// Step 6: n_i = eigenvector of the smallest eigenvalue of
///   C_i = 1/k sum_j (p_j - pbar)(p_j - pbar)^T over the k nearest neighbours j of p_i,
/// flipped so that n_i . (viewpoint - p_i) >= 0. With fewer than 3 neighbours the normal is the
/// unit direction to the viewpoint.
void EstimateNormals(const KdTree& tree, const std::vector<Eigen::Vector3f>& points, int k,
                     const Eigen::Vector3f& viewpoint, int num_threads, std::vector<Eigen::Vector3f>* normals) {
  normals->resize(points.size());
  ParallelFor(points.size(), num_threads, [&](std::size_t begin, std::size_t end, int /*worker*/) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = begin; i < end; ++i) {
      const Eigen::Vector3f& p = points[i];
      const Eigen::Vector3f to_view = viewpoint - p;
      tree.Knn(p, k, &idx, &d2);
      Eigen::Vector3f n;
      if (idx.size() >= 3) {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::uint32_t j : idx) mean += points[j].cast<double>();
        mean /= static_cast<double>(idx.size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (std::uint32_t j : idx) {
          const Eigen::Vector3d d = points[j].cast<double>() - mean;
          cov.noalias() += d * d.transpose();
        }
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
        eig.computeDirect(cov);  // eigenvalues ascending
        n = eig.eigenvectors().col(0).cast<float>().normalized();
        if (!n.allFinite()) n = to_view.normalized();
      } else {
        n = to_view.normalized();
      }
      if (!n.allFinite()) n = Eigen::Vector3f::UnitZ();
      if (n.dot(to_view) < 0.0f) n = -n;
      (*normals)[i] = n;
    }
  }, /*min_per_thread=*/256);
}

/// Step 7 signs. An eigenvector's sign is arbitrary; relative_grasp_position (feature_layout.h)
/// reads it, so it must follow the object, not the cloud's frame: a tool turned on the table
/// must keep its handle at the same end of the major axis. With the table's upward normal u
/// (a removed plane) and heights h = u.(p - c), axis a is flipped so that
///   corr(a.(p - c), h) > 0    (it points where the object is taller: a hammer's head, a
///                              screwdriver's handle, an upright bottle's top),
/// when |corr| >= kSignDecisive; else so that the third central moment of a.(p - c) is positive
/// (toward the long tail of the points) when the standardized moment is >= kSignDecisive; else,
/// and always without a table, the largest-magnitude component of a in C is made positive
/// (yaw-dependent: the rule before 2026-12-24).
constexpr double kSignDecisive = 0.05;

void OrientAxis(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& c,
                const std::optional<Eigen::Vector3d>& up, Eigen::Ref<Eigen::Vector3d> a) {
  double st = 0.0, stt = 0.0, sttt = 0.0, sth = 0.0, shh = 0.0, sh = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - c;
    const double t = d.dot(a);
    st += t;
    stt += t * t;
    sttt += t * t * t;
    if (up) {
      const double h = d.dot(*up);
      sh += h;
      sth += t * h;
      shh += h * h;
    }
  }
  const double n = static_cast<double>(points.size());
  // c is the centroid, so sum t = sum h = 0 up to rounding; the sums are central moments.
  const double var_t = stt / n - (st / n) * (st / n);
  double sign = 0.0;
  if (up) {
    const double var_h = shh / n - (sh / n) * (sh / n);
    const double cov = sth / n - (st / n) * (sh / n);
    const double corr = var_t > 0.0 && var_h > 0.0 ? cov / std::sqrt(var_t * var_h) : 0.0;
    if (std::abs(corr) >= kSignDecisive) sign = corr;
  }
  if (sign == 0.0 && var_t > 0.0) {
    const double skew = (sttt / n) / std::pow(var_t, 1.5);
    if (std::abs(skew) >= kSignDecisive) sign = skew;
  }
  if (sign == 0.0) {
    Eigen::Index k;
    a.cwiseAbs().maxCoeff(&k);
    sign = a(k);
  }
  if (sign < 0.0) a = -a;
}

/// C = 1/N sum (p - c)(p - c)^T; axes = eigenvectors by descending eigenvalue; the major and
/// middle axes oriented by OrientAxis, and minor = major x middle (right-handed).
ObjectFrame ComputeObjectFrame(const std::vector<Eigen::Vector3f>& points, const std::optional<Eigen::Vector3d>& up) {
  ObjectFrame f;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p.cast<double>();
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = p.cast<double>() - c;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(points.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d axes;
  for (int j = 0; j < 3; ++j) axes.col(j) = eig.eigenvectors().col(2 - j);
  for (int j = 0; j < 2; ++j) OrientAxis(points, c, up, axes.col(j));
  axes.col(2) = axes.col(0).cross(axes.col(1)).normalized();
  f.centroid = c;
  f.axes = axes;
  f.eigenvalues = Eigen::Vector3d(eig.eigenvalues()(2), eig.eigenvalues()(1), eig.eigenvalues()(0));
  f.extent_min = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  f.extent_max = -f.extent_min;
  for (const auto& p : points) {
    // p_O = R_CO^T (p_C - p_CO)
    const Eigen::Vector3d p_O = axes.transpose() * (p.cast<double>() - c);
    f.extent_min = f.extent_min.cwiseMin(p_O);
    f.extent_max = f.extent_max.cwiseMax(p_O);
  }
  return f;
}

}  // namespace

absl::StatusOr<std::unique_ptr<PreparedCloud>> Preprocess(const PointCloud& input, const PreprocessOptions& options) {
  if (auto s = ValidateOptions(options); !s.ok()) return s;
  if (input.empty()) return absl::InvalidArgumentError("cloud is empty (0 points)");
  if (!input.normals.empty() && input.normals.size() != input.points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud has ", input.points.size(), " points but ",
                                                   input.normals.size(), " normals"));
  }
  if (!input.rgb.empty() && input.rgb.size() != input.points.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("cloud has ", input.points.size(), " points but ", input.rgb.size(), " colours"));
  }
  if (!input.viewpoint.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud viewpoint ", Vec(input.viewpoint.cast<double>()),
                                                   " is not finite"));
  }

  auto out = std::make_unique<PreparedCloud>();
  PreprocessStats& stats = out->stats;
  stats.input_points = input.size();
  const bool use_normals = options.use_input_normals && input.has_normals();

  // Steps 1-2: finite and inside the workspace (a used input normal must be finite too).
  Points pts;
  pts.p.reserve(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) {
    const Eigen::Vector3f& p = input.points[i];
    if (!p.allFinite() || (use_normals && !(input.normals[i].allFinite() && input.normals[i].norm() > 1e-6f))) {
      ++stats.non_finite_removed;
      continue;
    }
    if (!options.workspace.Contains(p)) {
      ++stats.outside_workspace_removed;
      continue;
    }
    pts.p.push_back(p);
    if (use_normals) pts.n.push_back(input.normals[i].normalized());
    if (input.has_rgb()) pts.rgb.push_back(input.rgb[i]);
  }
  auto nothing_left = [&](const char* after) {
    return absl::InvalidArgumentError(absl::StrCat(
        "no points left after ", after, ": input ", stats.input_points, ", non-finite ", stats.non_finite_removed,
        ", outside workspace ", stats.outside_workspace_removed,
        options.workspace.enabled
            ? absl::StrCat(" (workspace min ", Vec(options.workspace.min), " max ", Vec(options.workspace.max), ")")
            : std::string(),
        ", table plane ", stats.plane_removed));
  };
  if (pts.size() == 0) return nothing_left(stats.non_finite_removed == stats.input_points ? "dropping non-finite points"
                                                                                       : "cropping to the workspace");

  // Step 3: table plane n.x + d = 0, oriented so the viewpoint is on the free side.
  if (options.remove_table_plane) {
    Eigen::Vector4f coeffs;
    if (FitDominantPlane(pts.p, options, &coeffs)) {
      Plane plane;
      const double len = coeffs.head<3>().cast<double>().norm();
      plane.normal = coeffs.head<3>().cast<double>() / len;
      plane.offset = coeffs[3] / len;
      if (plane.SignedDistance(input.viewpoint.cast<double>()) < 0.0) {
        plane.normal = -plane.normal;
        plane.offset = -plane.offset;
      }
      // Keep what lies above the plane's band: the fixed inlier band, or the hysteresis band
      // (table_band.h).
      std::vector<double> distance(pts.size());
      for (std::size_t i = 0; i < pts.size(); ++i) distance[i] = plane.SignedDistance(pts.p[i].cast<double>());
      TableBandOptions band_options;
      band_options.threshold_m = options.plane_distance_threshold_m;
      band_options.weak_quantile = options.plane_weak_quantile;
      band_options.grow_radius_m = options.plane_grow_radius_m;
      const TableBand band = SelectAboveTable(pts.p, distance, band_options);
      for (char k : band.keep) stats.plane_removed += !k;
      pts.Keep(band.keep);
      stats.table_plane = plane;
      stats.plane_weak_threshold_m = band.weak_threshold_m;
      stats.plane_band_grown = band.grown;
      if (pts.size() == 0) return nothing_left("removing the table plane");
    }
  }

  // Step 4.
  if (options.voxel_size_m > 0.0) {
    if (auto s = VoxelDownsample(options.voxel_size_m, &pts); !s.ok()) return s;
  }
  stats.after_downsample = pts.size();
  out->voxel_size_m = std::max(0.0, options.voxel_size_m);

  // Step 5: the shared kd-tree, over the final point vector (which must not move afterwards).
  PointCloud& cloud = out->cloud;
  cloud.frame_id = input.frame_id;
  cloud.viewpoint = input.viewpoint;
  cloud.points = std::move(pts.p);
  cloud.rgb = std::move(pts.rgb);
  out->tree = std::make_unique<KdTree>(&cloud.points);

  // Step 6.
  if (use_normals) {
    cloud.normals = std::move(pts.n);
  } else {
    EstimateNormals(*out->tree, cloud.points, options.normal_neighbours, cloud.viewpoint, options.num_threads,
                    &cloud.normals);
  }

  // Step 7.
  std::optional<Eigen::Vector3d> up;
  if (stats.table_plane) up = stats.table_plane->normal.normalized();
  out->frame = ComputeObjectFrame(cloud.points, up);
  return out;
}

}  // namespace grasp
