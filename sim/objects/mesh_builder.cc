#include "sim/objects/mesh_builder.h"

#include <algorithm>
#include <cmath>

#include "sim/mesh_primitives.h"

namespace graspd::sim {

void MeshBuilder::AddLoft(const std::vector<std::vector<Eigen::Vector3d>>& rings,
                          const std::vector<PartLabel>& band_labels, PartLabel start_cap, PartLabel end_cap) {
  if (rings.size() < 2 || rings[0].size() < 3) return;
  const std::size_t k = rings[0].size();
  auto& m = out_->mesh;
  const std::size_t v0 = m.vertices.size(), t0 = m.triangles.size();
  for (const auto& ring : rings) {
    for (std::size_t s = 0; s < k; ++s) m.vertices.push_back(ring[std::min(s, ring.size() - 1)]);
  }
  auto idx = [&](std::size_t r, std::size_t s) { return static_cast<std::uint32_t>(v0 + r * k + (s % k)); };
  for (std::size_t r = 0; r + 1 < rings.size(); ++r) {
    const PartLabel label = r < band_labels.size() ? band_labels[r] : PartLabel::kBody;
    for (std::size_t s = 0; s < k; ++s) {
      // Quad (r,s) (r,s+1) (r+1,s+1) (r+1,s), same pattern as MakeCylinderMesh.
      m.triangles.push_back({idx(r, s), idx(r, s + 1), idx(r + 1, s + 1)});
      m.triangles.push_back({idx(r, s), idx(r + 1, s + 1), idx(r + 1, s)});
      out_->labels.push_back(label);
      out_->labels.push_back(label);
    }
  }
  // End caps: fans around the ring centroids, wound opposite to each other (topologically closed).
  const std::size_t last = rings.size() - 1;
  Eigen::Vector3d c_start = Eigen::Vector3d::Zero(), c_end = Eigen::Vector3d::Zero();
  for (std::size_t s = 0; s < k; ++s) {
    c_start += m.vertices[idx(0, s)];
    c_end += m.vertices[idx(last, s)];
  }
  const auto start = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.push_back(c_start / static_cast<double>(k));
  const auto end = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.push_back(c_end / static_cast<double>(k));
  for (std::size_t s = 0; s < k; ++s) {
    m.triangles.push_back({start, idx(0, s + 1), idx(0, s)});
    out_->labels.push_back(start_cap);
    m.triangles.push_back({end, idx(last, s), idx(last, s + 1)});
    out_->labels.push_back(end_cap);
  }
  FinishComponent(v0, t0);
}

void MeshBuilder::AddLathe(const std::vector<Eigen::Vector2d>& profile_rz, const std::vector<PartLabel>& band_labels,
                           PartLabel start_cap, PartLabel end_cap, int segments, const Eigen::Isometry3d& X_OL) {
  segments = std::max(segments, 3);
  std::vector<std::vector<Eigen::Vector3d>> rings;
  rings.reserve(profile_rz.size());
  for (const Eigen::Vector2d& rz : profile_rz) {
    std::vector<Eigen::Vector3d> ring;
    ring.reserve(segments);
    for (int s = 0; s < segments; ++s) {
      const double a = 2.0 * M_PI * s / segments;
      ring.push_back(X_OL * Eigen::Vector3d(rz.x() * std::cos(a), rz.x() * std::sin(a), rz.y()));
    }
    rings.push_back(std::move(ring));
  }
  AddLoft(rings, band_labels, start_cap, end_cap);
}

void MeshBuilder::AddBox(const Eigen::Vector3d& size, const Eigen::Isometry3d& X_OB, PartLabel label) {
  const TriangleMesh box = MakeBoxMesh(size);
  auto& m = out_->mesh;
  const std::size_t v0 = m.vertices.size(), t0 = m.triangles.size();
  for (const auto& v : box.vertices) m.vertices.push_back(X_OB * v);
  for (const auto& t : box.triangles) {
    m.triangles.push_back({static_cast<std::uint32_t>(t[0] + v0), static_cast<std::uint32_t>(t[1] + v0),
                           static_cast<std::uint32_t>(t[2] + v0)});
    out_->labels.push_back(label);
  }
  FinishComponent(v0, t0);
}

void MeshBuilder::FinishComponent(std::size_t first_vertex, std::size_t first_triangle) {
  auto& m = out_->mesh;
  // Signed volume V = sum a.(b x c) / 6 about the component's first vertex (translation-invariant
  // for a closed surface); V < 0 means inward triangles: swap two indices of each.
  const Eigen::Vector3d o = m.vertices[first_vertex];
  double volume6 = 0.0;
  for (std::size_t i = first_triangle; i < m.triangles.size(); ++i) {
    const auto& t = m.triangles[i];
    volume6 += (m.vertices[t[0]] - o).dot((m.vertices[t[1]] - o).cross(m.vertices[t[2]] - o));
  }
  if (volume6 < 0.0) {
    for (std::size_t i = first_triangle; i < m.triangles.size(); ++i) std::swap(m.triangles[i][1], m.triangles[i][2]);
  }
}

void MeshBuilder::RestOnGround() {
  if (out_->mesh.vertices.empty()) return;
  double min_z = out_->mesh.vertices[0].z();
  for (const auto& v : out_->mesh.vertices) min_z = std::min(min_z, v.z());
  for (auto& v : out_->mesh.vertices) v.z() -= min_z;
  for (auto& o : out_->openings) o.center.z() -= min_z;
}

}  // namespace graspd::sim
