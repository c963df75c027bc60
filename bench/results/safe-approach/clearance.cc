// Offline tool: the approach clearance of the grasps in a graspctl eval report (swept palm and
// opened fingers on the approach, as GripperSim moves them, to the prepared cloud). Usage:
//   clearance REPORT_DIR/report.json > REPORT_DIR/clearance.csv
// Build (from the repository root, after the release build):
//   see README.md in this directory.
// Columns (metres, to the nearest prepared point centre): palm, left, right = the swept palm and
// fingers of MakeSweptGripperBoxes (closing sweep included); fpalm = the swept palm again;
// fleft, fright = the opened fingers on the approach only (what clearance_tiers.py reads).
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/gripper.h"
#include "grasp/io/cloud_io.h"

using nlohmann::json;
static double BoxDist(const grasp::OrientedBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = b.rotation.transpose() * (p - b.center);
  const Eigen::Vector3d d = (q.cwiseAbs() - 0.5 * b.size).cwiseMax(0.0);
  return d.norm();
}
int main(int argc, char** argv) {
  std::ifstream f(argv[1]);
  json r = json::parse(f);
  grasp::GripperSpec spec;
  std::cout << "cloud,task,method,rank,palm,left,right,fpalm,fleft,fright\n";
  for (const json& c : r["clouds"]) {
    if (!c.contains("tasks")) continue;
    auto raw = grasp::ReadCloudFile(c["cloud"].get<std::string>());
    if (!raw.ok()) { std::cerr << raw.status() << "\n"; continue; }
    grasp::PreprocessOptions po; po.remove_table_plane = true; po.seed = 1;
    auto pc = grasp::Preprocess(*raw, po);
    if (!pc.ok()) { std::cerr << pc.status() << "\n"; continue; }
    const auto& pts = (*pc)->cloud.points;
    for (auto& [task, methods] : c["tasks"].items()) {
      for (auto& [method, list] : methods.items()) {
        if (!list.is_array()) continue;
        for (const json& g : list) {
          const auto& p = g["pose"];
          grasp::Grasp gr;
          gr.position = Eigen::Vector3d(p[0], p[1], p[2]);
          gr.rotation = Eigen::Quaterniond(p[6].get<double>(), p[3].get<double>(), p[4].get<double>(), p[5].get<double>()).normalized().toRotationMatrix();
          gr.width_m = p[7];
          const grasp::GripperBoxes s = grasp::MakeSweptGripperBoxes(gr, spec, 0.01);
          grasp::GripperBoxes fin = s;  // approach only: opened fingers, x in [open/2, open/2 + t]
          {
            const double w = gr.width_m, t = spec.finger_thickness_m;
            const double open = std::max(w, std::min(w + 0.02, spec.max_width_m));
            const Eigen::Vector3d size(t, spec.finger_width_m, spec.finger_length_m + spec.pre_grasp_distance_m);
            const Eigen::Vector3d zs = -gr.rotation.col(2) * (0.5 * spec.pre_grasp_distance_m);
            fin.left_finger = {gr.position - gr.rotation.col(0) * (0.5 * open + 0.5 * t) + zs, gr.rotation, size};
            fin.right_finger = {gr.position + gr.rotation.col(0) * (0.5 * open + 0.5 * t) + zs, gr.rotation, size};
          }
          double d[6] = {1e9, 1e9, 1e9, 1e9, 1e9, 1e9};
          for (const auto& pt : pts) {
            const Eigen::Vector3d x = pt.cast<double>();
            d[0] = std::min(d[0], BoxDist(s.palm, x));
            d[1] = std::min(d[1], BoxDist(s.left_finger, x));
            d[2] = std::min(d[2], BoxDist(s.right_finger, x));
            d[3] = std::min(d[3], BoxDist(fin.palm, x));
            d[4] = std::min(d[4], BoxDist(fin.left_finger, x));
            d[5] = std::min(d[5], BoxDist(fin.right_finger, x));
          }
          std::cout << c["cloud"].get<std::string>() << "," << task << "," << method << "," << g["rank"];
          for (double v : d) std::cout << "," << v;
          std::cout << "\n";
        }
      }
    }
  }
}
