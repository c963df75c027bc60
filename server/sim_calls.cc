#include "server/sim_calls.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include "absl/strings/str_cat.h"
#include "server/convert.h"
#include "server/validate.h"
#include "sim/prepared_object.h"
#include "sim/shake_simulator.h"

namespace graspd::server {
namespace {

bool Finite(const grasp::v1::Vector3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

absl::Status Invalid(const std::string& message) { return absl::InvalidArgumentError(message); }

// A positive finite value, or INVALID_ARGUMENT naming it.
absl::Status CheckPositive(double value, const char* what) {
  if (!std::isfinite(value) || value <= 0) return Invalid(absl::StrCat(what, " must be finite and > 0, got ", value));
  return absl::OkStatus();
}

absl::StatusOr<sim::TriangleMesh> DecodeMesh(const grasp::v1::SimMesh& m, const ServerOptions& options) {
  if (m.vertices().empty() || m.triangles().empty()) {
    return Invalid(absl::StrCat("object.mesh is empty: ", m.vertices().size(), " vertex bytes, ",
                                m.triangles().size(), " triangle bytes"));
  }
  if (m.vertices().size() % 12 != 0) {
    return Invalid(absl::StrCat("object.mesh.vertices has ", m.vertices().size(),
                                " bytes, not a multiple of 12 (3 float32 per vertex)"));
  }
  if (m.triangles().size() % 12 != 0) {
    return Invalid(absl::StrCat("object.mesh.triangles has ", m.triangles().size(),
                                " bytes, not a multiple of 12 (3 uint32 per triangle)"));
  }
  const std::size_t nv = m.vertices().size() / 12, nt = m.triangles().size() / 12;
  const auto cap = static_cast<std::size_t>(options.limits.max_sim_mesh_triangles);
  if (nt > cap || nv > 3 * cap) {
    return Invalid(absl::StrCat("object.mesh has ", nt, " triangles and ", nv,
                                " vertices, over the server cap max_sim_mesh_triangles ", cap));
  }
  sim::TriangleMesh mesh;
  mesh.vertices.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    float xyz[3];
    std::memcpy(xyz, m.vertices().data() + 12 * i, 12);  // little-endian hosts only (x86-64, arm64)
    mesh.vertices[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  }
  mesh.triangles.resize(nt);
  for (std::size_t i = 0; i < nt; ++i) std::memcpy(mesh.triangles[i].data(), m.triangles().data() + 12 * i, 12);
  return mesh;
}

absl::StatusOr<sim::SimObject> DecodeObject(const grasp::v1::SimObject& o, const ServerOptions& options) {
  sim::SimObject object;
  switch (o.shape_case()) {
    case grasp::v1::SimObject::kPrimitive: {
      const grasp::v1::SimPrimitive& p = o.primitive();
      object.type = sim::ShapeType::kPrimitive;
      switch (p.type()) {
        case grasp::v1::SimPrimitive::BOX:
          object.primitive.type = sim::PrimitiveType::kBox;
          if (!Finite(p.box_size())) return Invalid("object.primitive.box_size is not finite");
          object.primitive.box_size = FromProto(p.box_size());
          break;
        case grasp::v1::SimPrimitive::CYLINDER: object.primitive.type = sim::PrimitiveType::kCylinder; break;
        case grasp::v1::SimPrimitive::SPHERE: object.primitive.type = sim::PrimitiveType::kSphere; break;
        case grasp::v1::SimPrimitive::CAPSULE: object.primitive.type = sim::PrimitiveType::kCapsule; break;
        default: return Invalid(absl::StrCat("object.primitive.type ", static_cast<int>(p.type()), " is not a shape"));
      }
      object.primitive.radius_m = p.radius_m();
      object.primitive.length_m = p.length_m();
      break;
    }
    case grasp::v1::SimObject::kMesh: {
      auto mesh = DecodeMesh(o.mesh(), options);
      if (!mesh.ok()) return mesh.status();
      object.type = sim::ShapeType::kMesh;
      object.mesh = *std::move(mesh);
      break;
    }
    case grasp::v1::SimObject::kCloud: {
      auto layout = CheckCloudLayout(o.cloud(), options.limits.max_sim_cloud_points);
      if (!layout.ok()) {
        // Over the cap is a bad object here (the simulator's input), not a busy server.
        return Invalid(absl::StrCat("object.cloud: ", layout.status().message()));
      }
      std::size_t dropped = 0;
      auto cloud = DecodeCloud(o.cloud(), *layout, &dropped);
      if (!cloud.ok()) return Invalid(absl::StrCat("object.cloud: ", cloud.status().message()));
      object.type = sim::ShapeType::kCloud;
      object.cloud.points.reserve(cloud->points.size());
      for (const Eigen::Vector3f& p : cloud->points) object.cloud.points.push_back(p.cast<double>());
      const std::optional<sim::CloudModel> model = CloudModelFromProto(o.cloud_model(), sim::CloudModel::kConvexHull);
      if (!model) return Invalid(absl::StrCat("object.cloud_model ", static_cast<int>(o.cloud_model()), " is unknown"));
      object.cloud.model = *model;
      if (o.voxel_size_m() != 0) object.cloud.voxel_size_m = o.voxel_size_m();
      if (o.num_pieces() != 0) object.cloud.num_pieces = o.num_pieces();
      break;
    }
    default: return Invalid("object has no shape: set object.primitive, object.mesh or object.cloud");
  }
  if (!Finite(o.position())) return Invalid("object.position is not finite");
  object.position_CO = FromProto(o.position());
  if (o.has_orientation()) {
    const grasp::v1::Quaternion& q = o.orientation();
    const double norm = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > kQuaternionNormTolerance) {
      return Invalid(absl::StrCat("object.orientation (", q.x(), ", ", q.y(), ", ", q.z(), ", ", q.w(),
                                  ") is not a unit quaternion (norm ", norm, ")"));
    }
    object.rotation_CO = RotationFromProto(q);
  }
  if (o.has_density_kg_m3()) {
    if (absl::Status s = CheckPositive(o.density_kg_m3(), "object.density_kg_m3"); !s.ok()) return s;
    object.density_kg_m3 = o.density_kg_m3();
  }
  if (o.has_mass_kg()) {
    if (absl::Status s = CheckPositive(o.mass_kg(), "object.mass_kg"); !s.ok()) return s;
    object.mass_kg = o.mass_kg();
  }
  if (o.has_friction()) {
    // The core accepts 0 (a frictionless experiment); the service asks for a real contact.
    if (absl::Status s = CheckPositive(o.friction(), "object.friction"); !s.ok()) return s;
    object.friction = o.friction();
  }
  return object;
}

absl::Status ApplyProtocol(const grasp::v1::ShakeProtocol& p, sim::ShakeOptions* o) {
  if (p.has_grip_force_n()) o->protocol.grip_force_n = p.grip_force_n();
  if (p.has_lift_height_m()) o->protocol.lift_height_m = p.lift_height_m();
  if (p.has_shake_duration_s()) o->protocol.shake_duration_s = p.shake_duration_s();
  if (p.has_shake_frequency_hz()) o->protocol.shake_frequency_hz = p.shake_frequency_hz();
  if (p.has_shake_linear_amplitude_m()) o->protocol.shake_linear_amplitude_m = p.shake_linear_amplitude_m();
  if (p.has_shake_angular_amplitude_rad()) o->protocol.shake_angular_amplitude_rad = p.shake_angular_amplitude_rad();
  if (p.has_max_drift_m()) o->success.max_drift_m = p.max_drift_m();
  if (p.has_max_rotation_rad()) o->success.max_rotation_rad = p.max_rotation_rad();
  if (p.no_perturbation()) o->perturbation = sim::Perturbation{0, 0, 0, 0, 0, 0};
  switch (p.contact_model()) {
    case grasp::v1::CONTACT_MODEL_DEFAULT: break;
    case grasp::v1::CONTACT_MODEL_POINT_PATCH: o->physics = sim::PhysicsParams::PointPatch(); break;
    case grasp::v1::CONTACT_MODEL_PAD: o->physics = sim::PhysicsParams::PadModel(); break;
    default:
      return Invalid(absl::StrCat("protocol.contact_model ", static_cast<int>(p.contact_model()),
                                  " is not a ContactModel (0 default, 1 point patch, 2 pad)"));
  }
  return absl::OkStatus();
}

grasp::v1::TrialOutcome ToProto(sim::TrialOutcome outcome) {
  switch (outcome) {
    case sim::TrialOutcome::kHeld: return grasp::v1::HELD;
    case sim::TrialOutcome::kSlippedInLift: return grasp::v1::SLIPPED_IN_LIFT;
    case sim::TrialOutcome::kDroppedInShake: return grasp::v1::DROPPED_IN_SHAKE;
    case sim::TrialOutcome::kSlippedInShake: return grasp::v1::SLIPPED_IN_SHAKE;
    case sim::TrialOutcome::kCollidedOnApproach: return grasp::v1::COLLIDED_ON_APPROACH;
    case sim::TrialOutcome::kDidNotClose: return grasp::v1::DID_NOT_CLOSE;
    case sim::TrialOutcome::kUnstable: return grasp::v1::UNSTABLE;
  }
  return grasp::v1::TRIAL_OUTCOME_UNSPECIFIED;
}

void ToProto(const sim::TrialResult& t, grasp::v1::ShakeTrial* out) {
  out->set_outcome(ToProto(t.outcome));
  out->set_success(t.success);
  out->set_seed(t.seed);
  out->set_closed_width_m(t.closed_width_m);
  out->set_final_drift_m(t.final_drift_m);
  out->set_final_rotation_rad(t.final_rotation_rad);
  out->set_max_drift_m(t.max_drift_m);
  out->set_max_rotation_rad(t.max_rotation_rad);
  if (t.fall_time_s) out->set_fall_time_s(*t.fall_time_s);
  out->set_left_contact(t.left_contact);
  out->set_right_contact(t.right_contact);
  out->set_simulated_time_s(t.simulated_time_s);
  out->set_friction(t.perturbation.friction);
  out->set_mass_kg(t.perturbation.mass_kg);
  for (const sim::PoseSample& s : t.trajectory) {
    grasp::v1::PoseSample* p = out->add_trajectory();
    p->set_time_s(s.time_s);
    server::ToProto(s.p_GO, p->mutable_position());
    RotationToProto(s.q_GO.toRotationMatrix(), p->mutable_orientation());
  }
}

}  // namespace

absl::StatusOr<ValidatedShakeRequest> ValidateShakeRequest(const grasp::v1::ShakeTestRequest& request,
                                                           const ServerOptions& options) {
  ValidatedShakeRequest out;
  if (request.grasps_size() == 0) return Invalid("grasps is empty: ShakeTest needs at least one grasp");
  if (request.num_trials() < 0) return Invalid(absl::StrCat("num_trials must be >= 0 (0 = 10), got ", request.num_trials()));
  const int trials = request.num_trials() == 0 ? 10 : request.num_trials();
  const std::int64_t work = static_cast<std::int64_t>(trials) * request.grasps_size();
  if (work > options.limits.max_sim_trials) {
    return absl::ResourceExhaustedError(absl::StrCat(request.grasps_size(), " grasps x ", trials, " trials = ", work,
                                                     " trials, over the server cap max_sim_trials ",
                                                     options.limits.max_sim_trials));
  }
  auto gripper = ResolveGripper(request.gripper(), options);
  if (!gripper.ok()) return gripper.status();
  out.gripper = *gripper;

  auto object = DecodeObject(request.object(), options);
  if (!object.ok()) return object.status();
  out.object = *std::move(object);

  out.options.num_trials = trials;
  out.options.max_trials = std::max(trials, out.options.max_trials);
  out.options.seed = request.seed();
  out.options.record_trajectory = request.record_trajectory();
  out.options.limits.max_mesh_triangles = static_cast<std::size_t>(options.limits.max_sim_mesh_triangles);
  out.options.limits.max_mesh_vertices = 3 * static_cast<std::size_t>(options.limits.max_sim_mesh_triangles);
  out.options.limits.max_cloud_points = static_cast<std::size_t>(options.limits.max_sim_cloud_points);
  if (absl::Status s = ApplyProtocol(request.protocol(), &out.options); !s.ok()) return s;
  if (absl::Status s = sim::ValidateSimObject(out.object, out.options.limits); !s.ok()) {
    return Invalid(absl::StrCat("object: ", s.message()));
  }

  for (int i = 0; i < request.grasps_size(); ++i) {
    const grasp::v1::Grasp& g = request.grasps(i);
    const std::string what = absl::StrCat("grasps[", i, "] (id ", g.id(), ")");
    auto core = GraspFromRequest(g, what);
    if (!core.ok()) return core.status();
    grasp::GripperSpec spec = out.gripper;
    if (g.pre_grasp_distance_m() != 0) {
      if (!std::isfinite(g.pre_grasp_distance_m()) || g.pre_grasp_distance_m() < 0) {
        return Invalid(absl::StrCat(what, ": pre_grasp_distance_m must be finite and >= 0, got ",
                                    g.pre_grasp_distance_m()));
      }
      spec.pre_grasp_distance_m = g.pre_grasp_distance_m();
    }
    if (absl::Status s = sim::ValidateShakeRequest(*core, spec, out.options); !s.ok()) {
      return Invalid(absl::StrCat(what, ": ", s.message()));
    }
    out.grasps.push_back(*core);
    out.specs.push_back(spec);
  }
  return out;
}

absl::Status RunShakeTests(const grasp::v1::ShakeTestRequest& request, const ValidatedShakeRequest& v,
                           const std::function<bool()>& cancelled, grasp::v1::ShakeTestResponse* response) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<sim::PreparedObject> prepared = sim::PrepareObject(v.object, v.options.limits);
  if (!prepared.ok()) return Invalid(absl::StrCat("object: ", prepared.status().message()));
  sim::ShakeSimulator simulator;
  for (std::size_t i = 0; i < v.grasps.size(); ++i) {
    absl::StatusOr<sim::ShakeResult> result = simulator.Run(*prepared, v.grasps[i], v.specs[i], v.options, cancelled);
    if (!result.ok()) {
      if (result.status().code() == absl::StatusCode::kCancelled) return result.status();
      return absl::Status(result.status().code(), absl::StrCat("grasps[", i, "]: ", result.status().message()));
    }
    grasp::v1::GraspShakeResult* out = response->add_results();
    out->set_grasp_id(request.grasps(static_cast<int>(i)).id());
    out->set_success_rate(result->success_rate);
    out->set_num_held(result->num_held);
    for (const sim::TrialResult& t : result->trials) ToProto(t, out->add_trials());
  }
  ToProto(v.gripper, response->mutable_gripper());
  response->set_object_mass_kg(prepared->mass.mass_kg);
  response->set_total_ms(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  return absl::OkStatus();
}

}  // namespace graspd::server
