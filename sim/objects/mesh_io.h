#pragma once
// Mesh files <-> LabelledMesh. Own small readers (no PCL: sim/ does not link PCL's IO).
//
// Formats, chosen by the (case-insensitive) extension:
//   .ply  ascii, binary_little_endian or binary_big_endian. Element `vertex` with x y z (any
//         scalar type); element `face` with a list `vertex_indices` (or `vertex_index`); an
//         optional face scalar `label` holds a PartLabel value (graspd extension; out-of-range
//         values are an error). Polygons are fan-triangulated. Header comments
//         "comment graspd_class <name>" and "comment graspd_part_rgb <part> r g b" restore the
//         class and part colours (written by WriteMeshFile). Other elements/properties are skipped.
//         "comment graspd_density <kg/m^3>" and "comment graspd_opening cx cy cz nx ny nz r"
//         restore the density and the openings (a container's mouth, which the teacher's pouring
//         rule tests); a malformed one is INVALID_ARGUMENT. A file with a class but no density
//         (written before 2026-12-24) gets the class's DefaultDensity.
//   .obj  `v x y z [...]` and `f i j k ...` (i, i/t, i//n, i/t/n; negative = relative), polygons
//         fan-triangulated. `usemtl NAME`, `g NAME` and `o NAME` set the label of the faces that
//         follow when NAME is a part name ("handle", "cap", ...; else kBody). The comments
//         "# graspd_class <name>", "# graspd_part_rgb <part> r g b", "# graspd_density" and
//         "# graspd_opening" as for PLY. Other
//         statements (vt, vn, s, mtllib, l, ...) are ignored.
// Loaded meshes are not checked for closedness (CountOpenOrInconsistentEdges tells).

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sim/objects/labelled_mesh.h"

namespace graspd::sim {

struct MeshReadOptions {
  double scale = 1.0;               ///< multiplies every coordinate (0.001 for a file in mm)
  bool rest_on_ground = false;      ///< translate so that min z = 0
  std::size_t max_vertices = 2000000;
  std::size_t max_triangles = 2000000;
};

/// Reads a .ply or .obj file. NOT_FOUND if it cannot be opened; INVALID_ARGUMENT for an unknown
/// extension or malformed content (message: path, line/element index and the problem), or more
/// vertices/triangles than the options allow.
absl::StatusOr<LabelledMesh> ReadMeshFile(const std::string& path, const MeshReadOptions& options = {});

/// Parsers on in-memory content; `name` only appears in error messages.
absl::StatusOr<LabelledMesh> ParsePly(std::string_view content, const MeshReadOptions& options = {},
                                      std::string_view name = "<ply>");
absl::StatusOr<LabelledMesh> ParseObj(std::string_view content, const MeshReadOptions& options = {},
                                      std::string_view name = "<obj>");

/// Writes .ply (binary little endian, double coordinates, face labels, class and colours in
/// comments) or .obj (%.9g coordinates, one `usemtl <part>` group per label). INVALID_ARGUMENT
/// for an invalid mesh or extension; INTERNAL if writing fails.
absl::Status WriteMeshFile(const std::string& path, const LabelledMesh& mesh);

}  // namespace graspd::sim
