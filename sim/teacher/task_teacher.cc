#include "sim/teacher/task_teacher.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "grasp/gripper.h"

namespace graspd::sim {
namespace {
constexpr std::array<std::string_view, kNumTasks> kTaskNames = {"pouring", "handover", "tool_use", "lift_up", "cap"};

int Idx(PartLabel l) { return static_cast<int>(l); }
std::string S(std::string_view v) { return std::string(v); }
}  // namespace

std::string_view TaskName(Task task) {
  const auto i = static_cast<std::size_t>(task);
  return i < kTaskNames.size() ? kTaskNames[i] : std::string_view("invalid");
}

absl::StatusOr<Task> ParseTask(std::string_view name) {
  const std::string n = absl::StrReplaceAll(absl::AsciiStrToLower(S(name)), {{"-", "_"}});
  for (std::size_t i = 0; i < kTaskNames.size(); ++i) {
    if (kTaskNames[i] == n) return static_cast<Task>(i);
  }
  if (n == "handle") return Task::kToolUse;
  if (n == "cork" || n == "corks") return Task::kCap;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown task '", S(name), "'; known: pouring, handover, tool_use, lift_up, cap"));
}

const std::vector<Task>& AllTasks() {
  static const std::vector<Task> kTasks = {Task::kPouring, Task::kHandover, Task::kToolUse, Task::kLiftUp, Task::kCap};
  return kTasks;
}

absl::Status TeacherOptions::Validate() const {
  if (!std::isfinite(sample_spacing_m) || sample_spacing_m < 2e-4 || sample_spacing_m > 0.05) {
    return absl::InvalidArgumentError(absl::StrCat("sample_spacing_m must be in [2e-4, 0.05], got ", sample_spacing_m));
  }
  if (max_samples < 100 || max_samples > 5000000) {
    return absl::InvalidArgumentError(absl::StrCat("max_samples must be in [100, 5e6], got ", max_samples));
  }
  if (min_grasped_samples < 1) {
    return absl::InvalidArgumentError(absl::StrCat("min_grasped_samples must be >= 1, got ", min_grasped_samples));
  }
  if (!std::isfinite(collision_tolerance_m) || collision_tolerance_m < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("collision_tolerance_m must be >= 0, got ", collision_tolerance_m));
  }
  if (!std::isfinite(lift_up_max_distance_ratio) || lift_up_max_distance_ratio <= 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("lift_up_max_distance_ratio must be > 0, got ", lift_up_max_distance_ratio));
  }
  if (!std::isfinite(cap_min_fraction) || cap_min_fraction <= 0.0 || cap_min_fraction > 1.0) {
    return absl::InvalidArgumentError(absl::StrCat("cap_min_fraction must be in (0, 1], got ", cap_min_fraction));
  }
  return absl::OkStatus();
}

struct TaskTeacher::Counts {
  std::array<int, kNumPartLabels> grasped{};
  std::array<int, kNumPartLabels> covered{};
  int grasped_solid = 0;
  int penetrating = 0;
  PartLabel penetrated_part = PartLabel::kBody;
  double com_distance_m = 0.0;
  double com_region_distance_m = 0.0;
};

absl::StatusOr<TaskTeacher> TaskTeacher::Create(LabelledMesh mesh_O, const TeacherOptions& options) {
  if (auto s = ValidateLabelledMesh(mesh_O); !s.ok()) return s;
  if (auto s = options.Validate(); !s.ok()) return s;
  TaskTeacher t;
  t.mesh_ = std::move(mesh_O);
  t.options_ = options;
  t.solid_ = SampleLabelledSurface(t.mesh_, options.sample_spacing_m, options.min_samples_per_part,
                                   options.max_samples, options.seed);
  // Opening discs: a square grid of the sample spacing, clipped to the disc, in the plane
  // spanned by (e1, e2), both orthogonal to the opening's normal.
  for (const Opening& o : t.mesh_.openings) {
    const Eigen::Vector3d n = o.normal.normalized();
    const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    const double s = options.sample_spacing_m;
    const int k = static_cast<int>(std::ceil(o.radius_m / s));
    for (int i = -k; i <= k; ++i) {
      for (int j = -k; j <= k; ++j) {
        if (std::hypot(i * s, j * s) <= o.radius_m) t.opening_disc_.push_back(o.center + i * s * e1 + j * s * e2);
      }
    }
  }
  const MassProperties mp = LabelledMeshMass(t.mesh_);
  const Eigen::AlignedBox3d box = MeshBounds(t.mesh_.mesh);
  t.com_O_ = mp.volume_m3 > 0.0 ? mp.center_of_mass : box.center();
  t.max_extent_m_ = box.sizes().maxCoeff();
  return t;
}

bool TaskTeacher::Applies(Task task) const {
  const ObjectClass c = mesh_.object_class;
  switch (task) {
    case Task::kPouring:
      return c == ObjectClass::kMug || c == ObjectClass::kGlass || c == ObjectClass::kBottle ||
             mesh_.HasPart(PartLabel::kOpening);
    case Task::kHandover:
    case Task::kLiftUp:
      return true;
    case Task::kToolUse:
      return mesh_.HasPart(PartLabel::kHandle) &&
             (mesh_.HasPart(PartLabel::kBlade) || mesh_.HasPart(PartLabel::kHead) ||
              mesh_.HasPart(PartLabel::kShaft) || mesh_.HasPart(PartLabel::kTip));
    case Task::kCap:
      return mesh_.HasPart(PartLabel::kCap);
  }
  return false;
}

TaskTeacher::Counts TaskTeacher::Count(const grasp::Grasp& g, const grasp::GripperSpec& spec) const {
  Counts c;
  const grasp::GripperBoxes boxes = grasp::MakeGripperBoxes(g, spec);
  // Cheap reject: nothing farther from the grasp centre than the gripper's bounding radius.
  double reach = 0.0;
  for (const grasp::OrientedBox* b : {&boxes.closing_region, &boxes.left_finger, &boxes.right_finger, &boxes.palm}) {
    reach = std::max(reach, (b->center - g.position).norm() + 0.5 * b->size.norm());
  }
  const double reach2 = reach * reach;
  const double shrink = -options_.collision_tolerance_m;
  for (const LabelledSample& s : solid_) {
    if ((s.p_O - g.position).squaredNorm() > reach2) continue;
    const int l = Idx(s.label);
    if (grasp::BoxContains(boxes.closing_region, s.p_O)) {
      ++c.grasped[l];
      ++c.covered[l];
      ++c.grasped_solid;
      continue;
    }
    const bool in_finger = grasp::BoxContains(boxes.left_finger, s.p_O) || grasp::BoxContains(boxes.right_finger, s.p_O);
    if (in_finger) ++c.covered[l];
    if (grasp::BoxContains(boxes.left_finger, s.p_O, shrink) || grasp::BoxContains(boxes.right_finger, s.p_O, shrink) ||
        grasp::BoxContains(boxes.palm, s.p_O, shrink)) {
      if (c.penetrating++ == 0) c.penetrated_part = s.label;
    }
  }
  const int opening = Idx(PartLabel::kOpening);
  for (const Eigen::Vector3d& p : opening_disc_) {
    if ((p - g.position).squaredNorm() > reach2) continue;
    if (grasp::BoxContains(boxes.closing_region, p)) {
      ++c.grasped[opening];
      ++c.covered[opening];
    } else if (grasp::BoxContains(boxes.left_finger, p) || grasp::BoxContains(boxes.right_finger, p)) {
      ++c.covered[opening];
    }
  }
  c.com_distance_m = (g.position - com_O_).norm();
  // Distance to the box: c_B = R_OB^T (c - p_OB), excess e = max(|c_B| - half size, 0), d = |e|.
  const Eigen::Vector3d c_B = boxes.closing_region.rotation.transpose() * (com_O_ - boxes.closing_region.center);
  c.com_region_distance_m =
      (c_B.cwiseAbs() - 0.5 * boxes.closing_region.size).cwiseMax(Eigen::Vector3d::Zero()).norm();
  return c;
}

TeacherLabel TaskTeacher::Decide(Task task, const Counts& c) const {
  TeacherLabel out;
  out.task = task;
  out.grasped = c.grasped;
  out.covered = c.covered;
  out.penetrating = c.penetrating;
  out.com_distance_m = c.com_distance_m;
  out.com_region_distance_m = c.com_region_distance_m;
  out.applicable = Applies(task);
  const std::string task_name = S(TaskName(task)), cls = S(ObjectClassName(mesh_.object_class));
  if (!out.applicable) {
    out.reason = absl::StrCat(task_name, " does not apply to a ", cls);
    return out;
  }
  if (c.grasped_solid < options_.min_grasped_samples) {
    out.reason = absl::StrCat("closes on air: ", c.grasped_solid, " surface samples in the closing region (< ",
                              options_.min_grasped_samples, ")");
    return out;
  }
  if (options_.reject_collisions && c.penetrating > 0) {
    out.reason = absl::StrCat("fingers or palm penetrate the ", S(PartLabelName(c.penetrated_part)), " (",
                              c.penetrating, " samples)");
    return out;
  }
  auto cov = [&](PartLabel l) { return c.covered[Idx(l)]; };
  auto grab = [&](PartLabel l) { return c.grasped[Idx(l)]; };
  switch (task) {
    case Task::kPouring: {
      for (PartLabel l : {PartLabel::kOpening, PartLabel::kCap, PartLabel::kHandle}) {
        if (cov(l) > 0) {
          out.reason = absl::StrCat("pouring: the hand covers the ", S(PartLabelName(l)), " (", cov(l), " samples)");
          return out;
        }
      }
      out.positive = true;
      out.reason = "pouring: opening and handle left free";
      return out;
    }
    case Task::kHandover:
      if (cov(PartLabel::kHandle) > 0) {
        out.reason = absl::StrCat("handover: the hand covers the handle (", cov(PartLabel::kHandle), " samples)");
        return out;
      }
      out.positive = true;
      out.reason = "handover: handle left free for the receiver";
      return out;
    case Task::kToolUse: {
      if (grab(PartLabel::kHandle) == 0) {
        out.reason = "tool_use: the closing region is not on the handle";
        return out;
      }
      for (PartLabel l : {PartLabel::kBlade, PartLabel::kHead, PartLabel::kShaft, PartLabel::kTip}) {
        if (cov(l) > 0) {
          out.reason = absl::StrCat("tool_use: the hand covers the ", S(PartLabelName(l)), " (", cov(l), " samples)");
          return out;
        }
      }
      out.positive = true;
      out.reason = "tool_use: on the handle, working end free";
      return out;
    }
    case Task::kLiftUp: {
      const double limit = options_.lift_up_max_distance_ratio * max_extent_m_;
      out.positive = c.com_region_distance_m <= limit;
      out.reason = absl::StrCat("lift_up: centre of mass ", c.com_region_distance_m, " m from the closing region (",
                                out.positive ? "<=" : ">", " ", limit, " m)");
      return out;
    }
    case Task::kCap: {
      const double fraction = static_cast<double>(grab(PartLabel::kCap)) / std::max(1, c.grasped_solid);
      out.positive = fraction >= options_.cap_min_fraction;
      out.reason = absl::StrCat("cap: ", grab(PartLabel::kCap), " of ", c.grasped_solid,
                                " grasped samples on the cap (fraction ", fraction, out.positive ? " >= " : " < ",
                                options_.cap_min_fraction, ")");
      return out;
    }
  }
  return out;
}

absl::StatusOr<std::array<TeacherLabel, kNumTasks>> TaskTeacher::LabelAll(const grasp::Grasp& grasp_C,
                                                                          const grasp::GripperSpec& spec,
                                                                          const Eigen::Isometry3d& X_CO) const {
  if (auto s = grasp::ValidateGrasp(grasp_C); !s.ok()) return s;
  if (auto s = grasp::ValidateGripperSpec(spec); !s.ok()) return s;
  if (!X_CO.matrix().allFinite()) return absl::InvalidArgumentError("X_CO is not finite");
  // X_OG = X_CO^-1 X_CG: p_OG = R_CO^T (p_CG - p_CO), R_OG = R_CO^T R_CG.
  grasp::Grasp g = grasp_C;
  const Eigen::Matrix3d R_OC = X_CO.linear().transpose();
  g.position = R_OC * (grasp_C.position - X_CO.translation());
  g.rotation = R_OC * grasp_C.rotation;
  const Counts counts = Count(g, spec);
  std::array<TeacherLabel, kNumTasks> out;
  for (int i = 0; i < kNumTasks; ++i) out[i] = Decide(static_cast<Task>(i), counts);
  return out;
}

absl::StatusOr<TeacherLabel> TaskTeacher::Label(const grasp::Grasp& grasp_C, const grasp::GripperSpec& spec, Task task,
                                                const Eigen::Isometry3d& X_CO) const {
  auto all = LabelAll(grasp_C, spec, X_CO);
  if (!all.ok()) return all.status();
  return (*all)[static_cast<int>(task)];
}

}  // namespace graspd::sim
