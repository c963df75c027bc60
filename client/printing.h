#pragma once
// graspctl output: the proto3 JSON mapping (--json) or readable tables.

#include <ostream>
#include <string>

#include <google/protobuf/message.h>

#include "absl/status/statusor.h"
#include "grasp/v1/grasp_planner.pb.h"

namespace graspd::client {

/// The proto3 JSON mapping of `message` (lowerCamelCase names, indented). Fields without
/// presence are printed even when zero; unset `optional` scores stay absent.
absl::StatusOr<std::string> ToJson(const google::protobuf::Message& message);

void PrintScoreTable(const grasp::v1::ScoreGraspsResponse& response, std::ostream& out);
void PrintEvaluateTable(const grasp::v1::EvaluateGraspsResponse& response, std::ostream& out);
void PrintTasksTable(const grasp::v1::ListTasksResponse& response, std::ostream& out);

}  // namespace graspd::client
