#pragma once
// Relative free volume of paper 002 §2.2: "the volume of the part of the object enclosed by the
// grasp cuboid divided by the volume of the object". The object's solid is approximated by the
// convex hull of its cells (a single view closes its unseen side with flat faces; concavities
// such as a cup's inside count as object). The part inside the closing box is measured on a
// 6 x 3 x 5 lattice of the box (closing x axis x approach):
//   relative_free_volume = (inside lattice points / 90) * V_box / V_hull, clamped to [0, 1].

#include <array>
#include <vector>

#include <Eigen/Core>

#include "grasp/features/object_cells.h"
#include "grasp/types.h"

namespace grasp {

class ObjectHull {
 public:
  /// qhull of the cell centroids (averaged over 2 x 2 x 2 cell blocks); invalid (volume 0) for
  /// flat or tiny objects.
  static ObjectHull Build(const ObjectCells& cells);

  bool valid() const { return volume_ > 0.0; }
  double volume() const { return volume_; }
  /// p inside (or within `margin` of) the hull.
  bool Contains(const Eigen::Vector3d& p, double margin = 0.0) const;
  /// True if one facet plane has every corner strictly on its outer side (then the box they
  /// span misses the hull).
  bool SeparatedByAFacet(const std::array<Eigen::Vector3d, 8>& corners) const;

 private:
  Eigen::Matrix<double, 3, Eigen::Dynamic> normals_;
  Eigen::VectorXd offsets_;
  double volume_ = 0.0;
};

/// 0 when the hull is invalid or the box is empty.
double RelativeFreeVolume(const ObjectHull& hull, const Grasp& grasp, const GripperSpec& spec);

}  // namespace grasp
