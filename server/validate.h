#pragma once
// Request validation: everything that can be checked without touching the points one by one
// (sizes, field layouts, limits, poses, task and gripper names). Runs on the gRPC thread; the
// O(points) decode and finite-value scan is DecodeCloud (convert.h) on a worker.
// Every error names the offending field and value:
//   INVALID_ARGUMENT   malformed cloud layout, pose, workspace, scene or option;
//   NOT_FOUND          unknown task or gripper;
//   RESOURCE_EXHAUSTED more points / candidates / grasps than the configured caps.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grasp/pipeline.h"
#include "grasp/types.h"
#include "grasp/v1/grasp_planner.pb.h"
#include "server/answer_validation.h"
#include "server/model_registry.h"
#include "server/server_options.h"

namespace graspd::server {

/// Where one PointCloud2 field lives inside a point.
struct FieldLayout {
  bool present = false;
  std::uint32_t offset = 0;
  int datatype = 0;  ///< grasp.v1.PointField.Datatype value
};

/// The checked shape of a request cloud; DecodeCloud reads the points with it.
struct CloudLayout {
  enum class Kind { kPacked, kCloud2 };
  Kind kind = Kind::kPacked;
  std::int64_t num_points = 0;
  bool has_normals = false;
  bool has_rgb = false;
  // PointCloud2 only:
  FieldLayout x, y, z, normal_x, normal_y, normal_z, rgb;
  std::uint32_t point_step = 0, row_step = 0, width = 0, height = 0;
  bool drop_non_finite = false;  ///< is_dense == false: NaN points are dropped, not rejected
};

/// Checks the byte sizes and field layout of `cloud` and the point cap.
absl::StatusOr<CloudLayout> CheckCloudLayout(const grasp::v1::PointCloud& cloud, std::int64_t max_points);

/// A ScoreGrasps request, checked and resolved against the server's registries.
struct ValidatedScoreRequest {
  CloudLayout layout;
  grasp::PlanOptions plan;                  ///< max_grasps and candidates resolved from defaults
  grasp::Scene scene;
  grasp::GripperSpec gripper;
  std::shared_ptr<const TaskModel> model;   ///< null for a task-agnostic request
  int max_grasps = 0;                       ///< grasps to return (>= 1)
  int explain_features = 0;                 ///< > 0: explain each returned grasp (needs a model)
  AnswerValidationOptions validation;       ///< top_k 0 = not asked for
  bool safe_approach_first = false;         ///< RequestDefaults::safe_approach_*
  int safe_approach_within = 0;
  bool safe_approach_unoccluded = true;
  double safe_approach_clearance_m = 0.0;
};

absl::StatusOr<ValidatedScoreRequest> ValidateScoreRequest(const grasp::v1::ScoreGraspsRequest& request,
                                                           const ServerOptions& options,
                                                           const ModelRegistry& registry);

/// An EvaluateGrasps request, checked; `grasps` are the core poses (quaternions normalized).
struct ValidatedEvaluateRequest {
  CloudLayout layout;
  grasp::PlanOptions plan;
  grasp::Scene scene;
  grasp::GripperSpec gripper;
  std::shared_ptr<const TaskModel> model;
  std::vector<grasp::Grasp> grasps;
  int explain_features = 0;                 ///< as in ValidatedScoreRequest
};

absl::StatusOr<ValidatedEvaluateRequest> ValidateEvaluateRequest(const grasp::v1::EvaluateGraspsRequest& request,
                                                                 const ServerOptions& options,
                                                                 const ModelRegistry& registry);

/// The gripper named `name` (empty = options.default_gripper); NOT_FOUND listing the known ones.
absl::StatusOr<grasp::GripperSpec> ResolveGripper(const std::string& name, const ServerOptions& options);

/// A request grasp as a core pose: finite position, set unit quaternion (normalized), finite
/// width >= 0; INVALID_ARGUMENT prefixed with `what` (e.g. "grasps[3] (id 7)").
absl::StatusOr<grasp::Grasp> GraspFromRequest(const grasp::v1::Grasp& grasp, const std::string& what);

/// |q| may differ from 1 by at most this before a quaternion is rejected as non-unit.
inline constexpr double kQuaternionNormTolerance = 1e-3;

}  // namespace graspd::server
