#pragma once
// MeshBuilder: appends closed, outward-oriented, labelled components to a LabelledMesh. The
// procedural objects are unions of three kinds of component:
//  - a loft: rings of K points each (same K, same winding), joined band by band, both ends closed
//    by a fan around the ring's centroid;
//  - a lathe: a loft whose rings are circles about z with radii/heights from an (r, z) profile;
//  - a box.
// Each component is made outward by its signed volume (flipped when negative), so a caller need
// not care about the winding of its rings. No-copy of the target: holds a pointer.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/objects/labelled_mesh.h"

namespace graspd::sim {

class MeshBuilder {
 public:
  explicit MeshBuilder(LabelledMesh* out) : out_(out) {}

  /// @param rings >= 2 rings of K >= 3 points in O.
  /// @param band_labels label of band i (between ring i and i+1); size rings.size() - 1.
  void AddLoft(const std::vector<std::vector<Eigen::Vector3d>>& rings,
               const std::vector<PartLabel>& band_labels, PartLabel start_cap, PartLabel end_cap);

  /// Surface of revolution about the z axis of frame L, placed at X_OL: ring i is the circle of
  /// radius profile_rz[i].x() > 0 at height profile_rz[i].y(), `segments` points around.
  void AddLathe(const std::vector<Eigen::Vector2d>& profile_rz, const std::vector<PartLabel>& band_labels,
                PartLabel start_cap, PartLabel end_cap, int segments,
                const Eigen::Isometry3d& X_OL = Eigen::Isometry3d::Identity());

  /// A box with full sides `size`, centred at X_OB.
  void AddBox(const Eigen::Vector3d& size, const Eigen::Isometry3d& X_OB, PartLabel label);

  /// Translates every vertex so that the minimum z is 0 (the object rests on z = 0); moves the
  /// openings alike.
  void RestOnGround();

 private:
  void FinishComponent(std::size_t first_vertex, std::size_t first_triangle);
  LabelledMesh* out_;
};

}  // namespace graspd::sim
