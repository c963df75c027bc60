#include "grasp/features/openings.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "grasp/features/shape_primitives.h"

namespace grasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSectors = 12;

void TangentBasis(const Eigen::Vector3d& a, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  Eigen::Vector3d helper = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *u = a.cross(helper).normalized();
  *v = a.cross(*u);
}

struct Circle {
  Eigen::Vector3d center, normal;
  double radius = 0.0;
};

// Distance from p to the circle: w = p - c, h = n.w, rho = |w - h n|, d = sqrt(h^2 + (rho - r)^2).
double DistanceToCircle(const Circle& c, const Eigen::Vector3d& p, double* h_out = nullptr, double* rho_out = nullptr) {
  const Eigen::Vector3d w = p - c.center;
  const double h = c.normal.dot(w);
  const double rho = (w - h * c.normal).norm();
  if (h_out) *h_out = h;
  if (rho_out) *rho_out = rho;
  return std::sqrt(h * h + (rho - c.radius) * (rho - c.radius));
}

// Circumcircle of p0, p1, p2: a = p1 - p0, b = p2 - p0, n = a x b,
// c = p0 + ((|a|^2 b - |b|^2 a) x n) / (2 |n|^2).
bool CircleThrough(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, Circle* out) {
  const Eigen::Vector3d a = p1 - p0, b = p2 - p0;
  const Eigen::Vector3d n = a.cross(b);
  const double n2 = n.squaredNorm();
  if (n2 < 1e-18) return false;
  out->center = p0 + (a.squaredNorm() * b - b.squaredNorm() * a).cross(n) / (2.0 * n2);
  out->radius = (out->center - p0).norm();
  out->normal = n / std::sqrt(n2);
  return true;
}

std::vector<int> Inliers(const std::vector<Eigen::Vector3d>& pts, const Circle& c, double tol) {
  std::vector<int> in;
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    if (DistanceToCircle(c, pts[i]) <= tol) in.push_back(i);
  }
  return in;
}

// Least squares on the inliers: plane normal = min-variance direction, circle by the 2-D fit.
bool Refine(const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& in, Circle* c) {
  if (in.size() < 5) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : in) mean += pts[i];
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : in) cov += (pts[i] - mean) * (pts[i] - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d n = eig.eigenvectors().col(0);
  Eigen::Vector3d u, v;
  TangentBasis(n, &u, &v);
  std::vector<Eigen::Vector2d> planar;
  planar.reserve(in.size());
  for (int i : in) planar.emplace_back((pts[i] - mean).dot(u), (pts[i] - mean).dot(v));
  Eigen::Vector2d c2;
  double r = 0.0;
  if (!FitCircle2d(planar, &c2, &r)) return false;
  c->center = mean + c2.x() * u + c2.y() * v;
  c->normal = n;
  c->radius = r;
  return true;
}

int SectorsCovered(const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& in, const Circle& c) {
  Eigen::Vector3d u, v;
  TangentBasis(c.normal, &u, &v);
  bool hit[kSectors] = {};
  for (int i : in) {
    const Eigen::Vector3d w = pts[i] - c.center;
    const double angle = std::atan2(w.dot(v), w.dot(u)) + kPi;  // [0, 2 pi]
    hit[std::min(kSectors - 1, static_cast<int>(angle / (2.0 * kPi) * kSectors))] = true;
  }
  return static_cast<int>(std::count(hit, hit + kSectors, true));
}

}  // namespace

std::vector<int> BoundaryCells(const ObjectCells& cells) {
  std::vector<int> boundary;
  std::vector<double> angles;
  std::vector<Eigen::Vector3d> nbrs;
  for (int id = 0; id < static_cast<int>(cells.size()); ++id) {
    const Eigen::Vector3i& g = cells.coords[id];
    nbrs.clear();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const int j = cells.At(g.x() + dx, g.y() + dy, g.z() + dz);
          if (j >= 0) nbrs.push_back(cells.centroids[j] - cells.centroids[id]);
        }
    if (nbrs.size() < 3) continue;  // isolated cells are noise, not rims
    Eigen::Vector3d n = cells.normals[id];
    if (n.squaredNorm() < 0.5) {
      // No point normals: the normal of the neighbourhood (min-variance direction).
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& d : nbrs) cov += d * d.transpose();
      n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    }
    Eigen::Vector3d u, v;
    TangentBasis(n, &u, &v);
    angles.clear();
    for (const auto& d : nbrs) angles.push_back(std::atan2(d.dot(v), d.dot(u)));
    std::sort(angles.begin(), angles.end());
    // Largest gap between consecutive neighbour directions, including the wrap-around one.
    double max_gap = angles.front() + 2.0 * kPi - angles.back();
    for (std::size_t k = 1; k < angles.size(); ++k) max_gap = std::max(max_gap, angles[k] - angles[k - 1]);
    if (max_gap > 0.5 * kPi) boundary.push_back(id);
  }
  return boundary;
}

Opening DetectOpening(const ObjectCells& cells, const ObjectFrame& frame, std::uint64_t seed) {
  Opening best;
  const std::vector<int> boundary = BoundaryCells(cells);
  if (boundary.size() < 8) return best;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(boundary.size());
  for (int id : boundary) pts.push_back(cells.centroids[id]);

  const double s = cells.cell_size;
  const double tol = 0.75 * s;
  const double largest_extent = frame.extents().cwiseAbs().maxCoeff();
  const double r_min = 1.5 * s, r_max = std::max(r_min, 0.75 * largest_extent);

  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(pts.size()) - 1);
  const int iterations = 400;
  Circle best_circle;
  std::size_t best_count = 0;
  for (int it = 0; it < iterations; ++it) {
    const int i0 = pick(rng), i1 = pick(rng), i2 = pick(rng);
    if (i0 == i1 || i1 == i2 || i0 == i2) continue;
    Circle c;
    if (!CircleThrough(pts[i0], pts[i1], pts[i2], &c)) continue;
    if (c.radius < r_min || c.radius > r_max) continue;
    const std::size_t count = Inliers(pts, c, tol).size();
    if (count > best_count) {
      best_count = count;
      best_circle = c;
    }
  }
  if (best_count < 5) return best;

  std::vector<int> in = Inliers(pts, best_circle, tol);
  for (int pass = 0; pass < 2; ++pass) {
    Circle refined = best_circle;
    if (!Refine(pts, in, &refined)) break;
    std::vector<int> refined_in = Inliers(pts, refined, tol);
    if (refined_in.size() < in.size()) break;
    best_circle = refined;
    in.swap(refined_in);
  }
  const Circle& c = best_circle;
  if (c.radius < r_min || c.radius > r_max) return best;

  // Acceptance: a closed rim around a hole.
  const int sectors = SectorsCovered(pts, in, c);
  const double expected_rim_cells = 2.0 * kPi * c.radius / s;
  int cells_inside = 0;
  for (const auto& p : cells.centroids) {
    double h = 0.0, rho = 0.0;
    DistanceToCircle(c, p, &h, &rho);
    if (std::abs(h) < s && rho < 0.6 * c.radius) ++cells_inside;
  }
  const bool closed_rim = sectors >= 9;
  const bool enough = static_cast<double>(in.size()) >= std::max(8.0, 0.5 * expected_rim_cells);
  const bool hole = cells_inside <= std::max(2, static_cast<int>(0.1 * in.size()));
  best.inliers = static_cast<int>(in.size());
  best.sectors_covered = sectors;
  best.radius_m = c.radius;
  best.center = c.center;
  best.normal = c.normal;
  // Out of the object: away from the centroid.
  if (best.normal.dot(frame.centroid - best.center) > 0.0) best.normal = -best.normal;
  best.present = closed_rim && enough && hole;
  return best;
}

Eigen::Vector3d OpeningFeatures(const Opening& opening, const Eigen::Vector3d& p_CG_C, double largest_extent_m) {
  constexpr double kNeutralAngle = 0.5 * kPi;
  if (!opening.present) return {0.0, kNeutralAngle, 0.0};
  const Eigen::Vector3d w = p_CG_C - opening.center;
  const double along = opening.normal.dot(w);
  const double norm = w.norm();
  const double angle = norm > 1e-12 ? std::acos(std::clamp(along / norm, -1.0, 1.0)) : kNeutralAngle;
  return {1.0, angle, along / std::max(largest_extent_m, 1e-6)};
}

}  // namespace grasp
