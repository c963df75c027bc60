#include "sim/objects/labelled_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <utility>

#include "absl/strings/str_cat.h"

namespace graspd::sim {

bool LabelledMesh::HasPart(PartLabel label) const {
  return std::find(labels.begin(), labels.end(), label) != labels.end();
}

absl::Status ValidateLabelledMesh(const LabelledMesh& m) {
  if (m.mesh.triangles.empty()) return absl::InvalidArgumentError("labelled mesh has no triangles");
  if (m.labels.size() != m.mesh.triangles.size()) {
    return absl::InvalidArgumentError(absl::StrCat("labelled mesh has ", m.labels.size(), " labels for ",
                                                   m.mesh.triangles.size(), " triangles"));
  }
  for (std::size_t i = 0; i < m.mesh.vertices.size(); ++i) {
    if (!m.mesh.vertices[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("labelled mesh vertex ", i, " is not finite"));
    }
  }
  const std::size_t n = m.mesh.vertices.size();
  for (std::size_t i = 0; i < m.mesh.triangles.size(); ++i) {
    for (std::uint32_t v : m.mesh.triangles[i]) {
      if (v >= n) {
        return absl::InvalidArgumentError(
            absl::StrCat("labelled mesh triangle ", i, " uses vertex ", v, " of ", n));
      }
    }
    if (m.labels[i] == PartLabel::kTable || m.labels[i] == PartLabel::kNone ||
        static_cast<int>(m.labels[i]) >= kNumPartLabels) {
      return absl::InvalidArgumentError(absl::StrCat("labelled mesh triangle ", i, " has label ",
                                                     static_cast<int>(m.labels[i]), " which is not a part"));
    }
  }
  if (!std::isfinite(m.density_kg_m3) || m.density_kg_m3 <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("labelled mesh density must be > 0, got ", m.density_kg_m3));
  }
  return absl::OkStatus();
}

Eigen::AlignedBox3d MeshBounds(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  return box;
}

namespace {
double TriangleArea(const TriangleMesh& m, const std::array<std::uint32_t, 3>& t) {
  const Eigen::Vector3d& a = m.vertices[t[0]];
  return 0.5 * (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).norm();
}
}  // namespace

double PartArea(const LabelledMesh& m, PartLabel label) {
  double area = 0.0;
  for (std::size_t i = 0; i < m.mesh.triangles.size(); ++i) {
    if (m.labels[i] == label) area += TriangleArea(m.mesh, m.mesh.triangles[i]);
  }
  return area;
}

std::size_t CountOpenOrInconsistentEdges(const TriangleMesh& mesh) {
  // Directed edge (a -> b) counts +1 on key (min, max) when a < b and -1 otherwise; a closed,
  // consistently oriented mesh uses each undirected edge once in each direction: uses = 2, sum = 0.
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::pair<int, int>> edges;  // (uses, signed sum)
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      e.first += 1;
      e.second += a < b ? 1 : -1;
    }
  }
  std::size_t bad = 0;
  for (const auto& [key, e] : edges) {
    if (e.first != 2 || e.second != 0) ++bad;
  }
  return bad;
}

MassProperties LabelledMeshMass(const LabelledMesh& m) {
  return ClosedMeshMassProperties(m.mesh.vertices, m.mesh.triangles, m.density_kg_m3);
}

LabelledMesh TransformMesh(const LabelledMesh& m, const Eigen::Isometry3d& X_AO) {
  LabelledMesh out = m;
  for (auto& v : out.mesh.vertices) v = X_AO * v;
  for (auto& o : out.openings) {
    o.center = X_AO * o.center;
    o.normal = X_AO.linear() * o.normal;
  }
  return out;
}

std::vector<LabelledSample> SampleLabelledSurface(const LabelledMesh& m, double spacing_m,
                                                  std::size_t min_per_part, std::size_t max_total,
                                                  std::uint64_t seed) {
  std::vector<LabelledSample> samples;
  if (m.mesh.triangles.empty() || m.labels.size() != m.mesh.triangles.size() || !(spacing_m > 0.0)) {
    return samples;
  }
  // Per part: cumulative areas of its triangles (for area-weighted triangle picks).
  std::array<std::vector<std::pair<double, std::uint32_t>>, kNumPartLabels> cumulative;
  for (std::size_t i = 0; i < m.mesh.triangles.size(); ++i) {
    auto& c = cumulative[static_cast<std::size_t>(m.labels[i])];
    const double prev = c.empty() ? 0.0 : c.back().first;
    c.emplace_back(prev + TriangleArea(m.mesh, m.mesh.triangles[i]), static_cast<std::uint32_t>(i));
  }
  // n_l = max(min_per_part, A_l / spacing^2), then scaled so sum n_l <= max_total.
  std::array<std::size_t, kNumPartLabels> counts{};
  std::size_t total = 0;
  for (int l = 0; l < kNumPartLabels; ++l) {
    if (cumulative[l].empty() || cumulative[l].back().first <= 0.0) continue;
    const double area = cumulative[l].back().first;
    counts[l] = std::max(min_per_part, static_cast<std::size_t>(std::ceil(area / (spacing_m * spacing_m))));
    total += counts[l];
  }
  if (total > max_total && total > 0) {
    const double scale = static_cast<double>(max_total) / static_cast<double>(total);
    for (auto& c : counts) c = std::max<std::size_t>(c > 0 ? 1 : 0, static_cast<std::size_t>(c * scale));
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int l = 0; l < kNumPartLabels; ++l) {
    const auto& c = cumulative[l];
    for (std::size_t s = 0; s < counts[l]; ++s) {
      const double pick = uni(rng) * c.back().first;
      auto it = std::lower_bound(c.begin(), c.end(), std::make_pair(pick, std::uint32_t{0}));
      if (it == c.end()) it = std::prev(c.end());
      const auto& t = m.mesh.triangles[it->second];
      // Uniform point in a triangle: fold (u, v) back into the simplex.
      double u = uni(rng), v = uni(rng);
      if (u + v > 1.0) {
        u = 1.0 - u;
        v = 1.0 - v;
      }
      const Eigen::Vector3d& a = m.mesh.vertices[t[0]];
      const Eigen::Vector3d ab = m.mesh.vertices[t[1]] - a, ac = m.mesh.vertices[t[2]] - a;
      LabelledSample sample;
      sample.p_O = a + u * ab + v * ac;
      const Eigen::Vector3d n = ab.cross(ac);
      sample.normal_O = n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
      sample.label = static_cast<PartLabel>(l);
      sample.triangle = it->second;
      samples.push_back(sample);
    }
  }
  return samples;
}

absl::StatusOr<SimObject> ToSimObject(const LabelledMesh& mesh, const Eigen::Isometry3d& X_CO,
                                      std::optional<double> mass_kg, double friction) {
  if (auto s = ValidateLabelledMesh(mesh); !s.ok()) return s;
  if (!std::isfinite(friction) || friction < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("friction must be finite and >= 0, got ", friction));
  }
  if (mass_kg && (!std::isfinite(*mass_kg) || *mass_kg <= 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("mass_kg must be finite and > 0, got ", *mass_kg));
  }
  SimObject object = SimObject::Mesh(mesh.mesh, X_CO.translation());
  object.rotation_CO = X_CO.linear();
  object.density_kg_m3 = mesh.density_kg_m3;
  object.mass_kg = mass_kg;
  object.friction = friction;
  return object;
}

}  // namespace graspd::sim
