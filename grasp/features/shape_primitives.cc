#include "grasp/features/shape_primitives.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace grasp {
namespace {

// Orthonormal u, v with (u, v, a) right-handed.
void TangentBasis(const Eigen::Vector3d& a, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  Eigen::Vector3d helper = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *u = a.cross(helper).normalized();
  *v = a.cross(*u);
}

double Rms(double sum_sq, std::size_t n) { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }

// Sphere: |q|^2 = 2 c.q + k  <=>  [q^T 1] [2c; k] = |q|^2 (normal equations, 4x4).
bool FitSphere(const std::vector<Eigen::Vector3d>& q, Eigen::Vector3d* c, double* r) {
  if (q.size() < 4) return false;
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
  for (const auto& p : q) {
    const Eigen::Vector4d row(p.x(), p.y(), p.z(), 1.0);
    AtA += row * row.transpose();
    Atb += row * p.squaredNorm();
  }
  Eigen::FullPivLU<Eigen::Matrix4d> lu(AtA);
  if (lu.rank() < 4) return false;
  const Eigen::Vector4d x = lu.solve(Atb);
  *c = 0.5 * x.head<3>();
  const double r2 = x[3] + c->squaredNorm();
  if (!(r2 > 0.0)) return false;
  *r = std::sqrt(r2);
  return true;
}

// Capped cylinder around axis a through the origin of q: rms of min(|rho - r|, end-plane distance).
double CappedCylinderRms(const std::vector<Eigen::Vector3d>& q, const Eigen::Vector3d& a, double* radius) {
  Eigen::Vector3d u, v;
  TangentBasis(a, &u, &v);
  std::vector<Eigen::Vector2d> planar(q.size());
  double zmin = std::numeric_limits<double>::max(), zmax = -zmin;
  for (std::size_t i = 0; i < q.size(); ++i) {
    planar[i] = {q[i].dot(u), q[i].dot(v)};
    zmin = std::min(zmin, q[i].dot(a));
    zmax = std::max(zmax, q[i].dot(a));
  }
  Eigen::Vector2d c;
  double r = 0.0;
  if (!FitCircle2d(planar, &c, &r)) return std::numeric_limits<double>::infinity();
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double rho = (planar[i] - c).norm();
    const double z = q[i].dot(a);
    const double d = std::min(std::abs(rho - r), std::min(z - zmin, zmax - z));
    sum_sq += d * d;
  }
  *radius = r;
  return Rms(sum_sq, q.size());
}

// Box aligned with the columns of R: rms of the distance to the nearest face of the bounding box.
double BoxRms(const std::vector<Eigen::Vector3d>& q, const Eigen::Matrix3d& R) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  std::vector<Eigen::Vector3d> x(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    x[i] = R.transpose() * q[i];
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
  }
  double sum_sq = 0.0;
  for (const auto& xi : x) {
    const double d = std::min((xi - lo).minCoeff(), (hi - xi).minCoeff());
    sum_sq += d * d;
  }
  return Rms(sum_sq, q.size());
}

}  // namespace

bool FitCircle2d(const std::vector<Eigen::Vector2d>& q, Eigen::Vector2d* center, double* radius) {
  if (q.size() < 3) return false;
  // Centre the data for conditioning: q' = q - m.
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& p : q) m += p;
  m /= static_cast<double>(q.size());
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
  for (const auto& p : q) {
    const Eigen::Vector2d d = p - m;
    const Eigen::Vector3d row(d.x(), d.y(), 1.0);
    AtA += row * row.transpose();
    Atb += row * d.squaredNorm();
  }
  Eigen::FullPivLU<Eigen::Matrix3d> lu(AtA);
  if (lu.rank() < 3) return false;
  const Eigen::Vector3d x = lu.solve(Atb);
  const Eigen::Vector2d c = 0.5 * x.head<2>();
  const double r2 = x[2] + c.squaredNorm();
  if (!(r2 > 0.0)) return false;
  *center = c + m;
  *radius = std::sqrt(r2);
  return true;
}

Eigen::Vector2d Elongatedness(const ObjectFrame& frame) {
  Eigen::Vector3d L = frame.extents().cwiseAbs();
  std::sort(L.data(), L.data() + 3, std::greater<double>());
  if (!(L[0] > 0.0)) return Eigen::Vector2d::Zero();
  return {L[1] / L[0], L[2] / L[0]};
}

ShapePrimitiveFit FitShapePrimitives(const ObjectCells& cells, const ObjectFrame& frame) {
  ShapePrimitiveFit fit;
  const std::size_t n = cells.size();
  if (n < 4) return fit;
  // q_i = centroid_i - mean (conditioning; every fit is translation invariant).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& c : cells.centroids) mean += c;
  mean /= static_cast<double>(n);
  std::vector<Eigen::Vector3d> q(n);
  for (std::size_t i = 0; i < n; ++i) q[i] = cells.centroids[i] - mean;

  // s = mean half-extent of the two minor axes.
  Eigen::Vector3d L = frame.extents().cwiseAbs();
  std::sort(L.data(), L.data() + 3, std::greater<double>());
  const double s = std::max({0.25 * (L[1] + L[2]), cells.cell_size, 1e-3});
  auto score = [s](double rms) { return std::exp(-rms / (0.1 * s)); };

  // Sphere.
  Eigen::Vector3d c;
  double r = 0.0;
  fit.sphere_rms_m = std::numeric_limits<double>::infinity();
  if (FitSphere(q, &c, &r)) {
    double sum_sq = 0.0;
    for (const auto& p : q) sum_sq += std::pow((p - c).norm() - r, 2);
    fit.sphere_rms_m = Rms(sum_sq, n);
    fit.sphere_radius_m = r;
  }

  // Cylinder: candidate axes = normal-scatter axis + principal axes.
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  bool has_normals = false;
  for (const auto& nrm : cells.normals) {
    scatter += nrm * nrm.transpose();
    has_normals = has_normals || nrm.squaredNorm() > 0.5;
  }
  std::vector<Eigen::Vector3d> axes;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> scatter_eig(scatter);  // ascending eigenvalues
  if (has_normals) axes.push_back(scatter_eig.eigenvectors().col(0));
  for (int k = 0; k < 3; ++k) axes.push_back(frame.axes.col(k));
  fit.cylinder_rms_m = std::numeric_limits<double>::infinity();
  for (const auto& a : axes) {
    if (a.squaredNorm() < 0.5) continue;
    double radius = 0.0;
    const double rms = CappedCylinderRms(q, a.normalized(), &radius);
    if (rms < fit.cylinder_rms_m) {
      fit.cylinder_rms_m = rms;
      fit.cylinder_radius_m = radius;
      fit.cylinder_axis = a.normalized();
    }
  }

  // Cuboid: PCA frame and dominant-normal frame (n1 = most common normal direction, n2 = most
  // common direction orthogonal to it).
  fit.cuboid_rms_m = BoxRms(q, frame.axes);
  if (has_normals) {
    const Eigen::Vector3d n1 = scatter_eig.eigenvectors().col(2);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - n1 * n1.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig2(P * scatter * P);
    Eigen::Vector3d n2 = P * eig2.eigenvectors().col(2);
    if (n2.norm() > 1e-9) {
      n2.normalize();
      Eigen::Matrix3d R;
      R << n1, n2, n1.cross(n2);
      fit.cuboid_rms_m = std::min(fit.cuboid_rms_m, BoxRms(q, R));
    }
  }

  fit.sphere_score = std::isfinite(fit.sphere_rms_m) ? score(fit.sphere_rms_m) : 0.0;
  fit.cylinder_score = std::isfinite(fit.cylinder_rms_m) ? score(fit.cylinder_rms_m) : 0.0;
  fit.cuboid_score = score(fit.cuboid_rms_m);
  return fit;
}

}  // namespace grasp
