#pragma once
// Task model files: models::TrainedTaskModel <-> grasp.v1.TaskModel (proto/grasp/v1/task_model.proto)
// and binary save / load. Loading checks the file's structure (parse, format version, matrix
// shapes); TaskPredictor::Create (models/task/task_predictor.h) then checks the model's
// numerical consistency. The repository (model_repository.h) does both.

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grasp/v1/task_model.pb.h"
#include "models/task/task_model.h"

namespace graspd::server {

/// Field-by-field copy; the Cholesky factor is stored packed (lower triangle).
grasp::v1::TaskModel TaskModelToProto(const models::TrainedTaskModel& model);

/// @return INVALID_ARGUMENT when a matrix's data size disagrees with its shape, a label or
///         index does not fit its type, or the format version is not kTaskModelFormatVersion.
absl::StatusOr<models::TrainedTaskModel> TaskModelFromProto(const grasp::v1::TaskModel& proto);

/// Writes the binary message to `path` atomically (temporary file in the same directory, then
/// rename); creates missing parent directories. INTERNAL / PERMISSION_DENIED on I/O errors.
absl::Status SaveTaskModel(const models::TrainedTaskModel& model, const std::string& path);

/// NOT_FOUND if `path` cannot be opened; DATA_LOSS if it is not a parseable TaskModel;
/// INVALID_ARGUMENT from TaskModelFromProto. Messages start with the path.
absl::StatusOr<models::TrainedTaskModel> LoadTaskModel(const std::string& path);

}  // namespace graspd::server
