#include "client/cloud_convert.h"

#include <cstring>

#include "grasp/io/cloud_io.h"

namespace graspd::client {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the wire format is little-endian float32");

void EncodePacked(const grasp::PointCloud& cloud, grasp::v1::PointCloud* out) {
  out->set_frame_id(cloud.frame_id);
  out->mutable_viewpoint()->set_x(cloud.viewpoint.x());
  out->mutable_viewpoint()->set_y(cloud.viewpoint.y());
  out->mutable_viewpoint()->set_z(cloud.viewpoint.z());
  grasp::v1::PackedPoints* packed = out->mutable_packed();
  const std::size_t n = cloud.size();
  std::string* xyz = packed->mutable_xyz();
  xyz->resize(12 * n);
  for (std::size_t i = 0; i < n; ++i) std::memcpy(&(*xyz)[12 * i], cloud.points[i].data(), 12);
  if (cloud.has_normals()) {
    std::string* normals = packed->mutable_normals();
    normals->resize(12 * n);
    for (std::size_t i = 0; i < n; ++i) std::memcpy(&(*normals)[12 * i], cloud.normals[i].data(), 12);
  }
  if (cloud.has_rgb()) {
    std::string* rgb = packed->mutable_rgb();
    rgb->resize(3 * n);
    for (std::size_t i = 0; i < n; ++i) std::memcpy(&(*rgb)[3 * i], cloud.rgb[i].data(), 3);
  }
}

void EncodeCloud2(const grasp::PointCloud& cloud, grasp::v1::PointCloud* out) {
  out->set_frame_id(cloud.frame_id);
  out->mutable_viewpoint()->set_x(cloud.viewpoint.x());
  out->mutable_viewpoint()->set_y(cloud.viewpoint.y());
  out->mutable_viewpoint()->set_z(cloud.viewpoint.z());
  grasp::v1::PointCloud2* c = out->mutable_cloud2();
  const bool rgb = cloud.has_rgb();
  const std::uint32_t step = 16;
  const char* names[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    grasp::v1::PointField* f = c->add_fields();
    f->set_name(names[k]);
    f->set_offset(4 * k);
    f->set_datatype(grasp::v1::PointField::FLOAT32);
    f->set_count(1);
  }
  if (rgb) {
    grasp::v1::PointField* f = c->add_fields();
    f->set_name("rgb");
    f->set_offset(12);
    f->set_datatype(grasp::v1::PointField::FLOAT32);
    f->set_count(1);
  }
  const std::size_t n = cloud.size();
  c->set_height(1);
  c->set_width(static_cast<std::uint32_t>(n));
  c->set_point_step(step);
  c->set_row_step(static_cast<std::uint32_t>(step * n));
  c->set_is_bigendian(false);
  c->set_is_dense(true);
  std::string* data = c->mutable_data();
  data->assign(step * n, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(&(*data)[step * i], cloud.points[i].data(), 12);
    if (rgb) {
      // 0x00RRGGBB in a 32-bit word, the PCL/ROS packing.
      const std::uint32_t word = (std::uint32_t{cloud.rgb[i][0]} << 16) | (std::uint32_t{cloud.rgb[i][1]} << 8) |
                                 std::uint32_t{cloud.rgb[i][2]};
      std::memcpy(&(*data)[step * i + 12], &word, 4);
    }
  }
}

absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, const std::string& frame_id) {
  absl::StatusOr<grasp::PointCloud> read = grasp::ReadCloudFile(path);
  if (!read.ok()) return read.status();
  grasp::PointCloud finite;
  finite.viewpoint = read->viewpoint;
  finite.frame_id = frame_id.empty() ? (read->frame_id.empty() ? "cloud" : read->frame_id) : frame_id;
  const bool normals = read->has_normals(), rgb = read->has_rgb();
  LoadedCloud loaded;
  for (std::size_t i = 0; i < read->size(); ++i) {
    if (!read->points[i].allFinite() || (normals && !read->normals[i].allFinite())) {
      ++loaded.non_finite_dropped;
      continue;
    }
    finite.points.push_back(read->points[i]);
    if (normals) finite.normals.push_back(read->normals[i]);
    if (rgb) finite.rgb.push_back(read->rgb[i]);
  }
  loaded.points = finite.size();
  EncodePacked(finite, &loaded.proto);
  return loaded;
}

}  // namespace graspd::client
