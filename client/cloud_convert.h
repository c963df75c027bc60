#pragma once
// Cloud files → grasp.v1.PointCloud for graspctl (and tests): read with grasp::ReadCloudFile
// (.pcd/.ply/.xyz), drop non-finite points (the server rejects them in packed clouds), pack as
// little-endian float32 xyz (+ normals, rgb when the file has them).

#include <cstddef>
#include <string>

#include "absl/status/statusor.h"
#include "grasp/types.h"
#include "grasp/v1/point_cloud.pb.h"

namespace graspd::client {

/// Packs `cloud` as PackedPoints with its frame_id and viewpoint. Copies points as they are.
void EncodePacked(const grasp::PointCloud& cloud, grasp::v1::PointCloud* out);

/// Encodes `cloud` as a PointCloud2 (x, y, z FLOAT32 at offsets 0/4/8, rgb FLOAT32-packed at 12
/// when present; point_step 16, height 1) — the ROS layout, for clients and tests.
void EncodeCloud2(const grasp::PointCloud& cloud, grasp::v1::PointCloud* out);

struct LoadedCloud {
  grasp::v1::PointCloud proto;
  std::size_t points = 0;            ///< points sent
  std::size_t non_finite_dropped = 0;
};

/// Reads `path`, drops points with a non-finite coordinate and packs the rest.
/// `frame_id` empty = "cloud" (files carry no frame name).
absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, const std::string& frame_id = "");

}  // namespace graspd::client
