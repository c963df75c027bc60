#include "grasp/cloud/table_band.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "absl/strings/str_cat.h"

namespace grasp {
namespace {

using CellKey = std::array<std::int64_t, 3>;

struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::int64_t v : k) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull;
    return static_cast<std::size_t>(h);
  }
};

CellKey CellOf(const Eigen::Vector3f& p, double cell) {
  return {static_cast<std::int64_t>(std::floor(p.x() / cell)), static_cast<std::int64_t>(std::floor(p.y() / cell)),
          static_cast<std::int64_t>(std::floor(p.z() / cell))};
}

// w = clamp(-Q_q(below-plane distances within the threshold), floor, threshold) (header).
double WeakThreshold(const std::vector<double>& distance, const TableBandOptions& o) {
  std::vector<double> below;
  for (double d : distance) {
    if (d < 0.0 && d >= -o.threshold_m) below.push_back(d);
  }
  const double floor = std::min(o.weak_floor_m, o.threshold_m);
  if (below.empty()) return floor;
  const auto k = static_cast<std::ptrdiff_t>(o.weak_quantile * static_cast<double>(below.size() - 1));
  std::nth_element(below.begin(), below.begin() + k, below.end());
  return std::clamp(-below[static_cast<std::size_t>(k)], floor, o.threshold_m);
}

}  // namespace

TableBand SelectAboveTable(const std::vector<Eigen::Vector3f>& points, const std::vector<double>& distance,
                           const TableBandOptions& options) {
  const std::size_t n = points.size();
  TableBand out;
  out.keep.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) out.keep[i] = distance[i] > options.threshold_m;
  out.weak_threshold_m = options.threshold_m;
  if (options.weak_quantile <= 0.0) return out;

  out.weak_threshold_m = WeakThreshold(distance, options);
  // Weak points hashed into cells of the grow radius: a point's neighbours within r lie in the
  // 27 cells around its own.
  const double r = options.grow_radius_m;
  const float r2 = static_cast<float>(r * r);
  std::unordered_map<CellKey, std::vector<std::uint32_t>, CellHash> weak_cells;
  std::size_t weak = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (distance[i] > out.weak_threshold_m && distance[i] <= options.threshold_m) {
      weak_cells[CellOf(points[i], r)].push_back(static_cast<std::uint32_t>(i));
      ++weak;
    }
  }
  // Breadth-first growth from every seed, in index order (deterministic).
  std::vector<std::uint32_t> frontier;
  for (std::size_t i = 0; i < n; ++i) {
    if (out.keep[i]) frontier.push_back(static_cast<std::uint32_t>(i));
  }
  for (std::size_t head = 0; head < frontier.size() && !weak_cells.empty(); ++head) {
    const Eigen::Vector3f& p = points[frontier[head]];
    const CellKey c = CellOf(p, r);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = weak_cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == weak_cells.end()) continue;
          std::vector<std::uint32_t>& cell = it->second;
          // Move the reached points to the frontier; the rest stay for later steps.
          auto rest = std::partition(cell.begin(), cell.end(),
                                     [&](std::uint32_t j) { return (points[j] - p).squaredNorm() > r2; });
          for (auto j = rest; j != cell.end(); ++j) {
            out.keep[*j] = 1;
            frontier.push_back(*j);
            ++out.grown;
          }
          cell.erase(rest, cell.end());
          if (cell.empty()) weak_cells.erase(it);
        }
      }
    }
  }
  out.weak_dropped = weak - out.grown;
  return out;
}

absl::Status ValidatePlaneWeakQuantile(double q, absl::string_view field) {
  if (q >= 0.0 && q < 0.5) return absl::OkStatus();  // false for NaN
  return absl::InvalidArgumentError(absl::StrCat(field, " must be in [0, 0.5), got ", q));
}

}  // namespace grasp
