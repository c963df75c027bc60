#include "server/convert.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace graspd::server {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the wire format is little-endian; DecodeCloud memcpy's it (add byte swaps for big-endian hosts)");

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

Eigen::Vector3d FromProto(const grasp::v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Matrix3d RotationFromProto(const grasp::v1::Quaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
}

void ToProto(const Eigen::Vector3d& v, grasp::v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void RotationToProto(const Eigen::Matrix3d& R, grasp::v1::Quaternion* out) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // q and -q are the same rotation; keep w >= 0
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
  out->set_w(q.w());
}

void ToProto(const grasp::Plane& plane, grasp::v1::Plane* out) {
  ToProto(plane.normal, out->mutable_normal());
  out->set_offset(plane.offset);
}

grasp::GripperSpec FromProto(const grasp::v1::GripperSpec& s) {
  grasp::GripperSpec spec;
  spec.name = s.name();
  spec.max_width_m = s.max_width_m();
  spec.min_width_m = s.min_width_m();
  spec.finger_width_m = s.finger_width_m();
  spec.finger_length_m = s.finger_length_m();
  spec.finger_thickness_m = s.finger_thickness_m();
  spec.palm_depth_m = s.palm_depth_m();
  spec.pre_grasp_distance_m = s.pre_grasp_distance_m();
  spec.max_grip_force_n = s.max_grip_force_n();
  return spec;
}

void ToProto(const grasp::GripperSpec& spec, grasp::v1::GripperSpec* out) {
  out->set_name(spec.name);
  out->set_max_width_m(spec.max_width_m);
  out->set_min_width_m(spec.min_width_m);
  out->set_finger_width_m(spec.finger_width_m);
  out->set_finger_length_m(spec.finger_length_m);
  out->set_finger_thickness_m(spec.finger_thickness_m);
  out->set_palm_depth_m(spec.palm_depth_m);
  out->set_pre_grasp_distance_m(spec.pre_grasp_distance_m);
  out->set_max_grip_force_n(spec.max_grip_force_n);
}

grasp::Grasp GraspFromProto(const grasp::v1::Grasp& g) {
  grasp::Grasp grasp;
  grasp.id = g.id();
  grasp.position = FromProto(g.position());
  grasp.rotation = RotationFromProto(g.orientation());
  grasp.width_m = g.width_m();
  return grasp;
}

void GraspToProto(const grasp::Grasp& grasp, const grasp::GripperSpec& spec, grasp::v1::Grasp* out) {
  out->set_id(grasp.id);
  ToProto(grasp.position, out->mutable_position());
  RotationToProto(grasp.rotation, out->mutable_orientation());
  out->set_width_m(grasp.width_m);
  out->set_pre_grasp_distance_m(spec.pre_grasp_distance_m);
  ToProto(grasp.approach(), out->mutable_approach());
  ToProto(grasp.closing(), out->mutable_closing());
  ToProto(grasp.axis(), out->mutable_axis());
  // p_pre = p_CG - d_pre * approach
  ToProto(grasp.position - spec.pre_grasp_distance_m * grasp.approach(), out->mutable_pre_grasp_position());
}

// ---------- clouds ----------
namespace {

float ReadFloat(const char* p, int datatype) {
  if (datatype == grasp::v1::PointField::FLOAT64) {
    double d;
    std::memcpy(&d, p, sizeof d);
    return static_cast<float>(d);
  }
  float f;
  std::memcpy(&f, p, sizeof f);
  return f;
}

absl::Status NonFinite(std::size_t index, const Eigen::Vector3f& p) {
  return absl::InvalidArgumentError(absl::StrCat("cloud point ", index, " has a non-finite coordinate (", p.x(), ", ",
                                                 p.y(), ", ", p.z(), ")"));
}

absl::StatusOr<grasp::PointCloud> DecodePacked(const grasp::v1::PackedPoints& packed, const CloudLayout& layout) {
  grasp::PointCloud cloud;
  const std::size_t n = static_cast<std::size_t>(layout.num_points);
  cloud.points.resize(n);
  const char* xyz = packed.xyz().data();
  for (std::size_t i = 0; i < n; ++i) {
    float v[3];
    std::memcpy(v, xyz + 12 * i, 12);
    cloud.points[i] = {v[0], v[1], v[2]};
    if (!cloud.points[i].allFinite()) return NonFinite(i, cloud.points[i]);
  }
  if (layout.has_normals) {
    cloud.normals.resize(n);
    const char* normals = packed.normals().data();
    for (std::size_t i = 0; i < n; ++i) {
      float v[3];
      std::memcpy(v, normals + 12 * i, 12);
      cloud.normals[i] = {v[0], v[1], v[2]};
      if (!cloud.normals[i].allFinite()) {
        return absl::InvalidArgumentError(absl::StrCat("cloud normal ", i, " is not finite"));
      }
    }
  }
  if (layout.has_rgb) {
    cloud.rgb.resize(n);
    std::memcpy(cloud.rgb.data(), packed.rgb().data(), 3 * n);
  }
  return cloud;
}

absl::StatusOr<grasp::PointCloud> DecodeCloud2(const grasp::v1::PointCloud2& c, const CloudLayout& layout,
                                               std::size_t* dropped) {
  grasp::PointCloud cloud;
  const std::size_t n = static_cast<std::size_t>(layout.num_points);
  cloud.points.reserve(n);
  if (layout.has_normals) cloud.normals.reserve(n);
  if (layout.has_rgb) cloud.rgb.reserve(n);
  const char* data = c.data().data();
  std::size_t index = 0;
  for (std::uint32_t row = 0; row < layout.height; ++row) {
    for (std::uint32_t col = 0; col < layout.width; ++col, ++index) {
      const char* p = data + std::size_t{row} * layout.row_step + std::size_t{col} * layout.point_step;
      const Eigen::Vector3f xyz(ReadFloat(p + layout.x.offset, layout.x.datatype),
                                ReadFloat(p + layout.y.offset, layout.y.datatype),
                                ReadFloat(p + layout.z.offset, layout.z.datatype));
      if (!xyz.allFinite()) {
        if (!layout.drop_non_finite) return NonFinite(index, xyz);
        ++*dropped;
        continue;
      }
      cloud.points.push_back(xyz);
      if (layout.has_normals) {
        const Eigen::Vector3f nrm(ReadFloat(p + layout.normal_x.offset, layout.normal_x.datatype),
                                  ReadFloat(p + layout.normal_y.offset, layout.normal_y.datatype),
                                  ReadFloat(p + layout.normal_z.offset, layout.normal_z.datatype));
        if (!nrm.allFinite()) {
          return absl::InvalidArgumentError(absl::StrCat("cloud normal ", index, " is not finite"));
        }
        cloud.normals.push_back(nrm);
      }
      if (layout.has_rgb) {
        // PCL/ROS packing: a 32-bit word 0x00RRGGBB (bytes B, G, R, A in little-endian memory).
        std::uint32_t word;
        std::memcpy(&word, p + layout.rgb.offset, 4);
        cloud.rgb.push_back({static_cast<std::uint8_t>((word >> 16) & 0xff),
                             static_cast<std::uint8_t>((word >> 8) & 0xff), static_cast<std::uint8_t>(word & 0xff)});
      }
    }
  }
  if (cloud.points.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("cloud is empty: all ", n,
                                                   " points of the PointCloud2 (is_dense = false) are non-finite"));
  }
  return cloud;
}

}  // namespace

absl::StatusOr<grasp::PointCloud> DecodeCloud(const grasp::v1::PointCloud& cloud, const CloudLayout& layout,
                                              std::size_t* dropped) {
  *dropped = 0;
  absl::StatusOr<grasp::PointCloud> out =
      layout.kind == CloudLayout::Kind::kPacked ? DecodePacked(cloud.packed(), layout)
                                                : DecodeCloud2(cloud.cloud2(), layout, dropped);
  if (!out.ok()) return out;
  out->frame_id = cloud.frame_id();
  out->viewpoint = FromProto(cloud.viewpoint()).cast<float>();
  return out;
}

// ---------- responses ----------

void ToProto(const grasp::PreprocessStats& stats, double voxel_size_m, std::size_t non_finite_dropped,
             grasp::v1::PreprocessSummary* out) {
  out->set_input_points(stats.input_points + non_finite_dropped);
  out->set_non_finite_removed(stats.non_finite_removed + non_finite_dropped);
  out->set_outside_workspace_removed(stats.outside_workspace_removed);
  out->set_plane_removed(stats.plane_removed);
  out->set_points_used(stats.after_downsample);
  if (stats.table_plane) {
    ToProto(*stats.table_plane, out->mutable_removed_plane());
    out->set_plane_band_kept(stats.plane_band_grown);
    out->set_plane_weak_threshold_m(stats.plane_weak_threshold_m);
  }
  out->set_voxel_size_m(voxel_size_m);
}

void ToProto(const grasp::ObjectFrame& frame, grasp::v1::ObjectFrame* out) {
  ToProto(frame.centroid, out->mutable_centroid());
  RotationToProto(frame.axes, out->mutable_orientation());
  ToProto(frame.extent_min, out->mutable_extent_min());
  ToProto(frame.extent_max, out->mutable_extent_max());
}

void ToProto(const grasp::StageTimings& t, grasp::v1::StageTimings* out) {
  out->set_preprocess_ms(t.preprocess_ms);
  out->set_synthesis_ms(t.synthesis_ms);
  out->set_collision_ms(t.collision_ms);
  out->set_features_ms(t.features_ms);
  out->set_metrics_ms(t.metrics_ms);
}

void ToProto(const TaskInfo& info, grasp::v1::TaskInfo* out) {
  out->set_task(info.task);
  out->set_version(info.version);
  switch (info.state) {
    case TaskModelState::kLoading: out->set_status(grasp::v1::LOADING); break;
    case TaskModelState::kServing: out->set_status(grasp::v1::SERVING); break;
    case TaskModelState::kFailed: out->set_status(grasp::v1::FAILED); break;
    case TaskModelState::kUnloading: out->set_status(grasp::v1::UNLOADING); break;
  }
  out->set_status_message(info.status_message);
  for (const auto& [k, v] : info.metadata) (*out->mutable_metadata())[k] = v;
  for (const auto& [k, v] : info.training_metrics) (*out->mutable_training_metrics())[k] = v;
  for (const std::string& name : info.feature_names) out->add_feature_names(name);
  out->set_gripper(info.gripper);
  out->set_model_path(info.model_path);
}

void ScoresToProto(double geometric_score, const TaskScores* task_scores, grasp::v1::GraspScores* out) {
  out->set_geometric_score(geometric_score);
  if (task_scores == nullptr) return;
  if (task_scores->knn_vote) out->set_knn_vote(*task_scores->knn_vote);
  if (task_scores->kde_log_likelihood) out->set_kde_log_likelihood(*task_scores->kde_log_likelihood);
  if (task_scores->p_success) out->set_p_success(*task_scores->p_success);
  if (task_scores->p_success_variance) out->set_p_success_variance(*task_scores->p_success_variance);
  if (task_scores->success_rank) out->set_success_rank(*task_scores->success_rank);
}

grasp::v1::CollisionStatus ToProto(grasp::RejectReason reason) {
  switch (reason) {
    case grasp::RejectReason::kOk: return grasp::v1::COLLISION_FREE;
    case grasp::RejectReason::kCollidesWithCloud: return grasp::v1::COLLIDES_WITH_CLOUD;
    case grasp::RejectReason::kCollidesWithScene: return grasp::v1::COLLIDES_WITH_SCENE;
    case grasp::RejectReason::kTooWide: return grasp::v1::TOO_WIDE;
    case grasp::RejectReason::kEmptyClosingRegion: return grasp::v1::EMPTY_CLOSING_REGION;
  }
  return grasp::v1::COLLISION_STATUS_UNSPECIFIED;
}

void ToProto(const models::GraspExplanation& explanation, grasp::v1::GraspExplanation* out) {
  out->set_nearest_demonstration(static_cast<std::uint32_t>(std::max(explanation.nearest_demonstration, 0)));
  out->set_distance(explanation.distance);
  for (const models::FeatureContribution& f : explanation.features) {
    grasp::v1::FeatureContribution* c = out->add_features();
    c->set_feature(f.name);
    c->set_lmnn_weight(f.weight);
    c->set_value(f.value);
    c->set_demonstration_value(f.demonstration_value);
    c->set_contribution(f.contribution);
  }
}

std::optional<sim::CloudModel> CloudModelFromProto(grasp::v1::CloudModel model, sim::CloudModel when_unspecified) {
  switch (model) {
    case grasp::v1::CLOUD_MODEL_UNSPECIFIED: return when_unspecified;
    case grasp::v1::CONVEX_HULL: return sim::CloudModel::kConvexHull;
    case grasp::v1::CONVEX_PIECES: return sim::CloudModel::kConvexPieces;
    case grasp::v1::VOXEL_SPHERES: return sim::CloudModel::kVoxelSpheres;
    default: return std::nullopt;
  }
}

grasp::v1::CloudModel ToProto(sim::CloudModel model) {
  switch (model) {
    case sim::CloudModel::kConvexHull: return grasp::v1::CONVEX_HULL;
    case sim::CloudModel::kConvexPieces: return grasp::v1::CONVEX_PIECES;
    case sim::CloudModel::kVoxelSpheres: return grasp::v1::VOXEL_SPHERES;
  }
  return grasp::v1::CLOUD_MODEL_UNSPECIFIED;
}

}  // namespace graspd::server
