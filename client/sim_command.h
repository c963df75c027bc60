#pragma once
// graspctl sim: shake-test grasps in GripperSim (graspd or gripper-simd).
//   graspctl sim (--mesh FILE | --cloud FILE) (--grasp G ... | --grasps JSON | --from-score --task T --top K)
//                [--trials N] [--seed S] [--json]
// The object is the mesh when given, else the cloud (table plane removed with --remove-plane,
// voxel-downsampled to 3 mm, as a convex hull or --cloud-model). With --from-score the grasps are
// the top K answers of ScoreGrasps on --cloud (the sensor cloud), sent to the same --target.

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "client/commands.h"
#include "grasp/v1/grasp.pb.h"
#include "grasp/v1/gripper_sim.pb.h"

namespace graspd::client {

struct SimArgs {
  std::string mesh_path;            ///< .ply / .obj (sim::ReadMeshFile)
  double mesh_scale = 1.0;          ///< 0.001 for a mesh in millimetres
  std::string cloud_path;           ///< object cloud, and the sensor cloud for --from-score
  std::string cloud_model = "hull"; ///< hull | pieces | spheres
  bool remove_plane = false;
  std::vector<std::string> grasps;  ///< "x,y,z,qx,qy,qz,qw,width" (metres, quaternion x y z w)
  std::string grasps_path;          ///< JSON as for `evaluate --grasps`
  bool from_score = false;
  std::string task;                 ///< --from-score: ScoreGrasps task ("" = geometric)
  int top = 5;                      ///< --from-score: grasps to simulate
  int candidates = 0;
  std::string gripper;
  int trials = 10;
  std::uint64_t seed = 0;
  double density_kg_m3 = 0;         ///< 0 = the mesh file's class density or the server's default
  std::string contact_model;        ///< "" (server default) | point | pad (ShakeProtocol.contact_model)
  bool json = false;
};

int RunSim(const ClientOptions& options, const SimArgs& args, std::ostream& out, std::ostream& err);

/// The ShakeTest object for a cloud file: finite points, the table plane removed when asked,
/// 3 mm voxels (graspd's preprocessing), as `cloud_model` (hull | pieces | spheres).
/// false after printing why on `err`.
bool SimObjectFromCloudFile(const std::string& path, bool remove_plane, const std::string& cloud_model,
                            std::uint64_t seed, grasp::v1::SimObject* object, std::ostream& err);
/// The ShakeTest object for a .ply / .obj mesh (scaled); `file_density`: take the density the
/// file's header names (procedural meshes carry their class density).
bool SimObjectFromMeshFile(const std::string& path, double scale, bool file_density, grasp::v1::SimObject* object,
                           std::ostream& err);
/// Parses "x,y,z,qx,qy,qz,qw,width"; false with a message naming the bad field.
bool ParseGraspSpec(const std::string& text, std::uint32_t id, grasp::v1::Grasp* out, std::string* error);

}  // namespace graspd::client
