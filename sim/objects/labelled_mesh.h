#pragma once
// LabelledMesh: a triangle mesh of one object with a semantic part label and a colour per part,
// the common currency of the procedural objects, the mesh readers, the virtual depth camera and
// the task teacher.
//
// Frame O (object frame): metres, z up, the object resting on the plane z = 0 (min z = 0 for the
// procedural objects), origin under the object's footprint. Procedural meshes are closed unions
// of closed, outward-oriented components (a mug = body shell + handle tube whose ends sit inside
// the wall); components may overlap, so volume-based mass counts the overlap twice (a few
// percent for the handle/blade joints). All types are copyable values.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sim/mass_properties.h"
#include "sim/objects/part_label.h"
#include "sim/sim_object.h"

namespace graspd::sim {

using Rgb = std::array<std::uint8_t, 3>;

/// An opening of a container: the disc bounded by its rim, in O. `normal` points out of the
/// container (up for an upright mug).
struct Opening {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0;
};

struct LabelledMesh {
  ObjectClass object_class = ObjectClass::kUnknown;
  TriangleMesh mesh;               ///< p_OV_O [m]
  std::vector<PartLabel> labels;   ///< one per triangle
  std::array<Rgb, kNumPartLabels> part_rgb{};  ///< colour of each part (indexed by PartLabel)
  std::vector<Opening> openings;   ///< openings of a container (procedural mugs and glasses)
  double density_kg_m3 = 500.0;    ///< class-typical uniform density for the shake test
  std::uint64_t seed = 0;          ///< the seed RandomObject drew it from (0 for loaded meshes)

  std::size_t num_triangles() const { return mesh.triangles.size(); }
  bool HasPart(PartLabel label) const;
  const Rgb& ColorOf(PartLabel label) const { return part_rgb[static_cast<std::size_t>(label)]; }
};

/// Sizes agree (labels per triangle), indices in range, coordinates finite, labels are mesh
/// parts (not kTable/kNone), at least one triangle. Messages name the offending index/value.
absl::Status ValidateLabelledMesh(const LabelledMesh& mesh);

/// Axis-aligned bounds of the vertices in O (empty box for an empty mesh).
Eigen::AlignedBox3d MeshBounds(const TriangleMesh& mesh);

/// Summed triangle area of the triangles labelled `label` [m^2].
double PartArea(const LabelledMesh& mesh, PartLabel label);

/// Number of undirected edges not shared by exactly two triangles with opposite directions
/// (0 for a closed, consistently oriented mesh).
std::size_t CountOpenOrInconsistentEdges(const TriangleMesh& mesh);

/// Uniform-density mass properties of the (closed) mesh at mesh.density_kg_m3.
MassProperties LabelledMeshMass(const LabelledMesh& mesh);

/// The mesh expressed in frame A: p_AV = X_AO p_OV; openings moved alike.
LabelledMesh TransformMesh(const LabelledMesh& mesh, const Eigen::Isometry3d& X_AO);

/// A surface sample with its part.
struct LabelledSample {
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_O = Eigen::Vector3d::UnitZ();  ///< outward face normal
  PartLabel label = PartLabel::kBody;
  std::uint32_t triangle = 0;
};

/// Area-uniform samples per part: part l gets max(min_per_part, area_l / spacing^2) samples,
/// the total capped at max_total (scaled down proportionally). Seeded (std::mt19937_64).
std::vector<LabelledSample> SampleLabelledSurface(const LabelledMesh& mesh, double spacing_m,
                                                  std::size_t min_per_part, std::size_t max_total,
                                                  std::uint64_t seed);

/// The mesh as a shake-test object (SimObject::Mesh) placed at X_CO, density from the mesh
/// unless `mass_kg` is given. INVALID_ARGUMENT if the mesh is invalid or friction < 0.
absl::StatusOr<SimObject> ToSimObject(const LabelledMesh& mesh,
                                      const Eigen::Isometry3d& X_CO = Eigen::Isometry3d::Identity(),
                                      std::optional<double> mass_kg = std::nullopt, double friction = 0.8);

}  // namespace graspd::sim
