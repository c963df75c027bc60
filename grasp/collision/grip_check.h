#pragma once
// Does the cloud show object where the pads would grip it? The contacts a grasp's pads make when
// they close on the prepared cloud (FindJawContacts' closing model, quality_metrics.h), and how
// firmly: the angle of the contact normals to the closing direction (antipodal grasp, friction
// cone) and how far the contacts lie inside the pad faces.
//
// Why (bench/README.md, Evaluation, "Why the fingers closed on nothing"): on the seed-7 held-out
// set (reduced evaluation, pad contact model, zoo of 08deab9), DID_NOT_CLOSE in the ODE shake test
// (a pad touches nothing once closed) was 24 % of the trials of the 967 distinct top-5 grasps of
// all methods, most of it where no gripper part enters hidden space. On the true meshes it is
// decided by how far the object reaches into the pads: when the mesh reaches less than 4 mm past
// the fingertip edge 76 % of the trials did not close, 4-8 mm 39 %, 8-16 mm 19-25 %, 16-20 mm 8 %,
// >= 20 mm 0-1 %; and when the surface the first touch meets is inclined to the closing direction
// (cos < 0.85) 38-96 % (cos >= 0.95: 3 %). A fingertip edge that meets a slanted surface (a chord
// across a cylinder's near side, a rim) pushes the floating object out instead of squeezing it,
// and the 2 mm / 0.02 rad pose noise moves a shallow pad off altogether. Synthesis makes such
// grasps on purpose: the random height of paper 002 §2.3 (synthesizer.cc) often stops the
// fingertips just past the slab, on the near side of the body. The depth measured on the cloud
// (contact_depth_m below) separates the grasps as well: < 2 mm 76 % DID_NOT_CLOSE, 2-4 mm 53 %,
// 4-6 mm 18 %, 6-8 mm 12 %, 8-10 mm 5 %, >= 10 mm 0-1.5 % of the trials (>= 6 mm: 4.9 %, held
// 83 %; < 6 mm: 48 %, held 34 %). The cloud's contact normals (contact_cos; PCA normals at
// silhouettes and edges) are a weaker signal: among the grasps >= 6 mm deep, cos < 0.3 gave 10-11 %
// DID_NOT_CLOSE, cos >= 0.3 2 % (under the earlier point-patch physics they did not separate at
// all), so the antipodal test (GPD, ten Pas et al. 2017: the normals at both contacts within the
// friction cone of the closing direction) is available but off by default in CollisionOptions.
//
// Frames: grasp frame G with closing b (x), axis y, approach a (z, palm -> object); a pad face
// spans |y| <= finger_width/2, |z| <= finger_length/2, the fingertip edge at z = +L/2.

#include "grasp/cloud/prepared_cloud.h"
#include "grasp/types.h"

namespace grasp {

/// Grip of one grasp on the prepared cloud. Per pad: its contacts are the closing-region points
/// within max(voxel, 2 mm) of where the pad stops (JawContacts).
struct GripContacts {
  bool has_contact = false;   ///< both pads touch a point (else the other fields are 0)
  /// min over the pads of the mean |n . b| of the pad's contact normals (1 = the surface faces the
  /// pad squarely; a friction cone of coefficient mu holds cos >= 1 / sqrt(1 + mu^2)).
  double contact_cos = 0.0;
  /// min over the pads of L/2 - min_i z_i over the pad's contacts: how far past the fingertip
  /// edge the deepest contact lies (0 = only the fingertip edge touches; L = the whole pad).
  double contact_depth_m = 0.0;
  std::size_t left_contacts = 0, right_contacts = 0;
};

/// @pre cloud has a tree (Preprocess output).
GripContacts AnalyzeGrip(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec);

}  // namespace grasp
