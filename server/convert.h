#pragma once
// proto (grasp.v1) <-> core (grasp::) conversion. With validate.{h,cc}, the only server files
// that see both the generated protobuf types and the core types. Functions taking proto input
// assume it passed validate.h unless they return a status.

#include <optional>
#include <vector>

#include <grpcpp/support/status.h>

#include "absl/status/statusor.h"
#include "grasp/pipeline.h"
#include "grasp/types.h"
#include "grasp/v1/grasp_planner.pb.h"
#include "server/model_registry.h"
#include "server/validate.h"
#include "sim/sim_object.h"

namespace graspd::server {

/// absl and gRPC share the google.rpc.Code numbering, so this is a cast plus the message.
grpc::Status ToGrpcStatus(const absl::Status& status);

// ---- geometry ----
Eigen::Vector3d FromProto(const grasp::v1::Vector3& v);
/// Rotation of a quaternion; normalizes it (callers reject non-unit ones first).
Eigen::Matrix3d RotationFromProto(const grasp::v1::Quaternion& q);
void ToProto(const Eigen::Vector3d& v, grasp::v1::Vector3* out);
/// The unit quaternion of R with w >= 0 (one sign, so equal rotations serialize equally).
void RotationToProto(const Eigen::Matrix3d& R, grasp::v1::Quaternion* out);
void ToProto(const grasp::Plane& plane, grasp::v1::Plane* out);

grasp::GripperSpec FromProto(const grasp::v1::GripperSpec& spec);
void ToProto(const grasp::GripperSpec& spec, grasp::v1::GripperSpec* out);

/// Pose and width of a request grasp (orientation normalized).
grasp::Grasp GraspFromProto(const grasp::v1::Grasp& grasp);
/// Pose, width, derived axes and pre-grasp position; scores are left for the caller.
void GraspToProto(const grasp::Grasp& grasp, const grasp::GripperSpec& spec, grasp::v1::Grasp* out);

// ---- clouds ----
/// Decodes the points of `cloud` laid out as `layout` (from CheckCloudLayout). INVALID_ARGUMENT
/// naming the point index for a non-finite coordinate (unless layout.drop_non_finite, in which
/// case such points are dropped and counted in *dropped).
absl::StatusOr<grasp::PointCloud> DecodeCloud(const grasp::v1::PointCloud& cloud, const CloudLayout& layout,
                                              std::size_t* dropped);

// ---- responses ----
void ToProto(const grasp::PreprocessStats& stats, double voxel_size_m, std::size_t non_finite_dropped,
             grasp::v1::PreprocessSummary* out);
void ToProto(const grasp::ObjectFrame& frame, grasp::v1::ObjectFrame* out);
void ToProto(const grasp::StageTimings& timings, grasp::v1::StageTimings* out);
void ToProto(const TaskInfo& info, grasp::v1::TaskInfo* out);
void ToProto(const models::GraspExplanation& explanation, grasp::v1::GraspExplanation* out);
void ScoresToProto(double geometric_score, const TaskScores* task_scores, grasp::v1::GraspScores* out);
grasp::v1::CollisionStatus ToProto(grasp::RejectReason reason);

// ---- simulation ----
/// The reconstruction a request names; CLOUD_MODEL_UNSPECIFIED is `when_unspecified` (the
/// callers differ: SimulateGrasp's cloud defaults to the hull, ScoreGrasps validation to convex
/// pieces). nullopt for a number that is no grasp.v1.CloudModel value: callers name the field.
std::optional<sim::CloudModel> CloudModelFromProto(grasp::v1::CloudModel model, sim::CloudModel when_unspecified);
grasp::v1::CloudModel ToProto(sim::CloudModel model);

}  // namespace graspd::server
