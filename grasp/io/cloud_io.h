#pragma once
// Point-cloud files <-> grasp::PointCloud (PCL IO behind this interface; no PCL in headers).
//
// Formats, chosen by the (case-insensitive) extension:
//   .pcd  PCL's PCD v0.7 (ascii, binary, binary_compressed). Fields x y z, optional rgb/rgba
//         (packed 0x00RRGGBB, any 4-byte type), optional normal_x normal_y normal_z; the
//         VIEWPOINT translation becomes PointCloud::viewpoint.
//   .ply  PLY (ascii or binary) vertices with x y z, optional red green blue and nx ny nz; the
//         viewpoint comes from a "comment graspd_viewpoint x y z" header line (written by
//         WriteCloudFile; PCL 1.13 does not return a PLY camera element), else 0.
//   .xyz  whitespace-separated text, one point a line: "x y z" or "x y z r g b" (r g b in
//         0..255); blank lines and lines starting with '#' are skipped; every point line must
//         have the same number of values.
// Points are returned as stored (non-finite ones included: Preprocess drops them). An rgb field
// is kept whenever the file has one, even if every value is 0.

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grasp/types.h"

namespace grasp {

/// Reads a .pcd, .ply or .xyz file. Errors: NOT_FOUND (no such file), INVALID_ARGUMENT (unknown
/// extension, malformed content, missing x/y/z), each naming the path and the problem.
absl::StatusOr<PointCloud> ReadCloudFile(const std::string& path);

/// Writes a .pcd (binary), .ply (binary; viewpoint in a "comment graspd_viewpoint x y z" line) or .xyz file,
/// with rgb and normals when the cloud has them. Errors: INVALID_ARGUMENT (unknown extension,
/// inconsistent sizes), INTERNAL (the write failed).
absl::Status WriteCloudFile(const std::string& path, const PointCloud& cloud);

}  // namespace grasp
