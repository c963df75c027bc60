#include "sim/datagen/dataset_generator.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "grasp/cloud/table_band.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/gripper.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/parallel_for.h"
#include "grasp/pipeline.h"
#include "sim/datagen/grasp_sampling.h"
#include "sim/objects/labelled_mesh.h"
#include "sim/objects/mesh_io.h"
#include "sim/objects/procedural_objects.h"
#include "sim/prepared_object.h"
#include "sim/shake_simulator.h"
#include "sim/teacher/task_teacher.h"

namespace graspd::sim {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): a well-mixed 64-bit stream; Seed(a, b, ...) keys one
// stream per purpose so that no two random choices share a seed.
std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
std::uint64_t Seed(std::uint64_t base, std::initializer_list<std::uint64_t> keys) {
  std::uint64_t s = SplitMix64(base);
  for (std::uint64_t k : keys) s = SplitMix64(s ^ SplitMix64(k + 0x632be59bd9b4e019ULL));
  return s;
}

// Debian's Abseil takes absl::string_view, not std::string_view.
std::string TaskStr(Task t) { return std::string(TaskName(t)); }
std::string ClassStr(ObjectClass c) { return std::string(ObjectClassName(c)); }

// Purposes of the seed streams.
enum Stream : std::uint64_t { kObject = 1, kView = 2, kNoise = 3, kSample = 4, kShake = 5, kPlan = 6, kYaw = 7 };

// Shortest text that reads back to the same double (bit-reproducible files).
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

absl::Status EnsureDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::InternalError(absl::StrCat("cannot create directory '", dir.string(), "': ", ec.message()));
  return absl::OkStatus();
}

struct Row {
  std::string object;  // "o3"
  int object_index = 0;  // 3
  ObjectClass object_class = ObjectClass::kUnknown;
  std::uint64_t object_seed = 0;
  int view = 0;
  grasp::Grasp grasp;
  double geometric_score = 0.0;
  std::array<int, kNumTasks> labels{};  // 1, 0, -1 = does not apply
  double success_rate = 0.0;
  bool success = false;
  Eigen::VectorXd features, metrics;
};

class CsvFiles {
 public:
  absl::Status Open(const std::filesystem::path& dir) {
    const auto& features = grasp::FeatureNames();
    const auto& metrics = grasp::QualityMetricNames();
    all_.open(dir / "grasps.csv");
    std::string header = "object,class,object_seed,view,grasp_id,px,py,pz,qx,qy,qz,qw,width_m,geometric_score";
    for (Task t : AllTasks()) absl::StrAppend(&header, ",label_", TaskStr(t));
    absl::StrAppend(&header, ",success_rate,success");
    for (const auto& f : features) absl::StrAppend(&header, ",f_", f);
    for (const auto& m : metrics) absl::StrAppend(&header, ",m_", m);
    all_ << header << "\n";
    for (Task t : AllTasks()) {
      auto& out = per_task_[static_cast<int>(t)];
      out.open(dir / "train" / absl::StrCat(TaskStr(t), ".csv"));
      std::string h;
      for (const auto& f : features) absl::StrAppend(&h, h.empty() ? "" : ",", f);
      for (const auto& m : metrics) absl::StrAppend(&h, ",m_", m);
      out << h << ",label,success,object_index\n";
    }
    success_.open(dir / "train" / "success.csv");
    std::string h;
    for (const auto& m : metrics) absl::StrAppend(&h, h.empty() ? "" : ",", m);
    success_ << h << ",success,object_index\n";
    if (!all_ || !success_) return absl::InternalError(absl::StrCat("cannot write CSV files in '", dir.string(), "'"));
    return absl::OkStatus();
  }

  void Write(const Row& r) {
    const Eigen::Quaterniond q(r.grasp.rotation);
    std::string line = absl::StrCat(r.object, ",", ClassStr(r.object_class), ",", r.object_seed, ",", r.view,
                                    ",", r.grasp.id);
    for (double v : {r.grasp.position.x(), r.grasp.position.y(), r.grasp.position.z(), q.x(), q.y(), q.z(), q.w(),
                     r.grasp.width_m, r.geometric_score}) {
      absl::StrAppend(&line, ",", Num(v));
    }
    for (int label : r.labels) absl::StrAppend(&line, ",", label < 0 ? "" : absl::StrCat(label));
    absl::StrAppend(&line, ",", Num(r.success_rate), ",", r.success ? 1 : 0);
    std::string features, metrics;
    for (Eigen::Index i = 0; i < r.features.size(); ++i) absl::StrAppend(&features, i ? "," : "", Num(r.features[i]));
    for (Eigen::Index i = 0; i < r.metrics.size(); ++i) absl::StrAppend(&metrics, i ? "," : "", Num(r.metrics[i]));
    all_ << line << "," << features << "," << metrics << "\n";
    for (int t = 0; t < kNumTasks; ++t) {
      if (r.labels[t] >= 0) {
        per_task_[t] << features << "," << metrics << "," << r.labels[t] << "," << (r.success ? 1 : 0) << ","
                     << r.object_index << "\n";
      }
    }
    success_ << metrics << "," << (r.success ? 1 : 0) << "," << r.object_index << "\n";
  }

  absl::Status Close() {
    all_.close();
    success_.close();
    bool ok = !all_.fail() && !success_.fail();
    for (auto& f : per_task_) {
      f.close();
      ok = ok && !f.fail();
    }
    return ok ? absl::OkStatus() : absl::InternalError("writing the CSV files failed");
  }

 private:
  std::ofstream all_, success_;
  std::array<std::ofstream, kNumTasks> per_task_;
};

nlohmann::json PoseJson(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  const Eigen::Quaterniond q(R);
  return {{"position", {p.x(), p.y(), p.z()}}, {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

// The teacher's verdict on `g` for every task as 1 (constraint met), 0 (not met), -1 (does not apply).
absl::StatusOr<TaskLabelRow> LabelRowOf(const TaskTeacher& teacher, const grasp::Grasp& g, const grasp::GripperSpec& gripper) {
  absl::StatusOr<std::array<TeacherLabel, kNumTasks>> labels = teacher.LabelAll(g, gripper);
  if (!labels.ok()) return labels.status();
  TaskLabelRow row;
  for (int t = 0; t < kNumTasks; ++t) row[t] = (*labels)[t].applicable ? ((*labels)[t].positive ? 1 : 0) : -1;
  return row;
}

}  // namespace

absl::Status DatasetOptions::Validate() const {
  if (classes.empty()) return absl::InvalidArgumentError("classes is empty");
  if (task_positives_per_view < 0 || task_positives_per_view > grasps_per_view) {
    return absl::InvalidArgumentError(absl::StrCat("task_positives_per_view must be in [0, grasps_per_view = ",
                                                   grasps_per_view, "], got ", task_positives_per_view));
  }
  if (objects_per_class < 1 || views_per_object < 1 || candidates_per_view < 1 || grasps_per_view < 1 ||
      shake_trials < 1 || threads < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "counts must be >= 1, got objects_per_class=", objects_per_class, " views_per_object=", views_per_object,
        " candidates_per_view=", candidates_per_view, " grasps_per_view=", grasps_per_view,
        " shake_trials=", shake_trials, " threads=", threads));
  }
  if (!(success_threshold > 0 && success_threshold <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat("success_threshold must be in (0, 1], got ", success_threshold));
  }
  if (absl::Status s = grasp::ValidatePlaneWeakQuantile(plane_weak_quantile, "plane_weak_quantile"); !s.ok()) return s;
  if (!(depth_noise_m >= 0 && depth_noise_m < 0.05)) {
    return absl::InvalidArgumentError(absl::StrCat("depth_noise_m must be in [0, 0.05) m, got ", depth_noise_m));
  }
  if (absl::Status s = intrinsics.Validate(); !s.ok()) return s;
  if (absl::Status s = grasp::ValidateGripperSpec(gripper); !s.ok()) return s;
  ShakeOptions shake_check = shake;
  shake_check.num_trials = shake_trials;
  return shake_check.Validate(gripper);
}

absl::StatusOr<DatasetSummary> GenerateDataset(const DatasetOptions& options, const std::string& out_dir,
                                               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const auto start = std::chrono::steady_clock::now();
  const std::filesystem::path dir(out_dir);
  for (const char* sub : {"", "train", "clouds", "meshes"}) {
    if (absl::Status s = EnsureDir(dir / sub); !s.ok()) return s;
  }
  CsvFiles csv;
  if (absl::Status s = csv.Open(dir); !s.ok()) return s;

  DatasetSummary summary;
  summary.positives.assign(kNumTasks, 0);
  summary.applicable.assign(kNumTasks, 0);
  const std::size_t total = options.classes.size() * options.objects_per_class * options.views_per_object *
                            static_cast<std::size_t>(options.grasps_per_view);
  std::size_t done = 0;
  nlohmann::json objects_json = nlohmann::json::array();

  int object_index = 0;
  for (ObjectClass object_class : options.classes) {
    for (int k = 0; k < options.objects_per_class; ++k, ++object_index) {
      const std::uint64_t object_seed = Seed(options.seed, {kObject, static_cast<std::uint64_t>(object_index)});
      absl::StatusOr<LabelledMesh> mesh = RandomObject(object_class, object_seed);
      if (!mesh.ok()) return mesh.status();
      double yaw_rad = 0.0;
      if (options.random_yaw) {
        std::mt19937_64 rng(Seed(options.seed, {kYaw, static_cast<std::uint64_t>(object_index)}));
        yaw_rad = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(rng);
        // X = T(c) R_z(yaw) T(-c), c the bounding-box centre on the table (z = 0 stays the table).
        Eigen::Vector3d c = MeshBounds(mesh->mesh).center();
        c.z() = 0.0;
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        X.translation() = c - X.linear() * c;
        *mesh = TransformMesh(*mesh, X);
      }
      const std::string name = absl::StrCat("o", object_index);
      if (absl::Status s = WriteMeshFile((dir / "meshes" / (name + ".ply")).string(), *mesh); !s.ok()) return s;
      absl::StatusOr<MeshRenderer> renderer = MeshRenderer::Create(*mesh);
      if (!renderer.ok()) return renderer.status();
      TeacherOptions teacher_options;
      teacher_options.seed = object_seed;
      absl::StatusOr<TaskTeacher> teacher = TaskTeacher::Create(*mesh, teacher_options);
      if (!teacher.ok()) return teacher.status();
      absl::StatusOr<SimObject> sim_object = ToSimObject(*mesh);
      if (!sim_object.ok()) return sim_object.status();
      absl::StatusOr<PreparedObject> prepared = PrepareObject(*sim_object, options.shake.limits);
      if (!prepared.ok()) return prepared.status();
      const Eigen::AlignedBox3d bounds = MeshBounds(mesh->mesh);

      nlohmann::json object_json = {{"name", name},
                                    {"class", ClassStr(object_class)},
                                    {"seed", object_seed},
                                    {"mesh", "meshes/" + name + ".ply"},
                                    {"mass_kg", prepared->mass.mass_kg},
                                    {"bounds_min", {bounds.min().x(), bounds.min().y(), bounds.min().z()}},
                                    {"bounds_max", {bounds.max().x(), bounds.max().y(), bounds.max().z()}},
                                    {"views", nlohmann::json::array()}};
      if (options.random_yaw) object_json["yaw_rad"] = yaw_rad;
      ++summary.objects;
      for (int v = 0; v < options.views_per_object; ++v) {
        const auto ukey = [&](Stream s) {
          return Seed(options.seed, {s, static_cast<std::uint64_t>(object_index), static_cast<std::uint64_t>(v)});
        };
        ViewSphere sphere = options.views;
        sphere.target_W = bounds.center();
        const CameraPose camera = RandomViewpoint(sphere, ukey(kView));
        RenderOptions render;
        render.frame = CloudFrame::kWorld;
        render.frame_id = "world";
        render.depth_noise_stddev_m = options.depth_noise_m;
        render.seed = ukey(kNoise);
        absl::StatusOr<RenderedCloud> rendered = renderer->Render(camera, options.intrinsics, render);
        if (!rendered.ok()) return rendered.status();
        const grasp::PointCloud cloud = DenseCloud(*rendered, /*drop_table=*/false);
        const std::string cloud_file = absl::StrCat("clouds/", name, "_v", v, ".pcd");

        // The request path graspd runs for a client that asks for table removal.
        grasp::PlanOptions plan_options;
        plan_options.preprocess.remove_table_plane = true;
        plan_options.preprocess.plane_weak_quantile = options.plane_weak_quantile;
        plan_options.preprocess.seed = ukey(kPlan);
        plan_options.synthesis.seed = ukey(kPlan);
        plan_options.features.seed = ukey(kPlan);
        plan_options.synthesis.num_candidates = options.candidates_per_view;
        plan_options.max_grasps = 0;
        // Every collision-free candidate, duplicates included, as when the shipped models'
        // data were generated: dropping them here changes which grasps are sampled for labels,
        // so it waits for a regeneration of models/zoo (bench/README, "Duplicate candidates").
        plan_options.duplicates.position_m = -1.0;
        grasp::Scene scene;
        scene.table = grasp::Plane{Eigen::Vector3d::UnitZ(), 0.0};
        absl::StatusOr<grasp::PlanResult> plan = grasp::PlanGrasps(cloud, scene, options.gripper, plan_options);
        if (!plan.ok() && absl::IsInvalidArgument(plan.status())) {
          // A view graspd would refuse (e.g. an object thinner than the table band: nothing is
          // left after plane removal) has nothing to label. It is skipped and listed, not fatal:
          // the other views do not depend on it (their seeds are keyed by object and view).
          ++summary.views_skipped;
          object_json["skipped_views"].push_back(
              nlohmann::json{{"view", v}, {"reason", std::string(plan.status().message())}});
          done += static_cast<std::size_t>(options.grasps_per_view);  // the progress reaches its total
          if (progress) progress(done, total);
          continue;
        }
        if (!plan.ok()) return plan.status();
        if (absl::Status s = grasp::WriteCloudFile((dir / cloud_file).string(), cloud); !s.ok()) return s;
        summary.candidates += plan->candidates_synthesized;
        summary.collision_free += plan->grasps.size();
        ++summary.views;

        // A seeded sample of the collision-free candidates (not the best ones: the models need
        // negatives too), in candidate order; with task_positives_per_view, teacher-positive
        // candidates of each task first.
        std::vector<std::size_t> order(plan->grasps.size());
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::mt19937_64 rng(ukey(kSample));
        std::shuffle(order.begin(), order.end(), rng);
        std::vector<TaskLabelRow> all_labels;
        if (options.task_positives_per_view > 0) {
          all_labels.resize(plan->grasps.size());
          for (std::size_t c = 0; c < plan->grasps.size(); ++c) {
            absl::StatusOr<TaskLabelRow> labels = LabelRowOf(*teacher, plan->grasps[c].grasp, options.gripper);
            if (!labels.ok()) return absl::Status(labels.status().code(), absl::StrCat(name, " view ", v, ": ", labels.status().message()));
            all_labels[c] = *labels;
          }
        }
        const std::vector<std::size_t> pick = PickLabelledGrasps(
            order, all_labels, static_cast<std::size_t>(options.grasps_per_view), options.task_positives_per_view);

        std::vector<Row> rows(pick.size());
        std::vector<absl::Status> errors(pick.size());
        grasp::ParallelFor(
            pick.size(), options.threads,
            [&](std::size_t begin, std::size_t end, int) {
              ShakeSimulator simulator;
              for (std::size_t i = begin; i < end; ++i) {
                const grasp::PlannedGrasp& planned = plan->grasps[pick[i]];
                Row& row = rows[i];
                row.object = name;
                row.object_index = object_index;
                row.object_class = object_class;
                row.object_seed = object_seed;
                row.view = v;
                row.grasp = planned.grasp;
                row.geometric_score = planned.geometric_score;
                row.features = plan->features.row(planned.row).transpose();
                row.metrics = plan->metrics.row(planned.row).transpose();
                // With task_positives_per_view every candidate is labelled already.
                if (!all_labels.empty()) {
                  row.labels = all_labels[pick[i]];
                } else {
                  absl::StatusOr<TaskLabelRow> labels = LabelRowOf(*teacher, planned.grasp, options.gripper);
                  if (!labels.ok()) {
                    errors[i] = labels.status();
                    continue;
                  }
                  row.labels = *labels;
                }
                ShakeOptions shake = options.shake;
                shake.num_trials = options.shake_trials;
                shake.seed = Seed(options.seed, {kShake, static_cast<std::uint64_t>(object_index),
                                                 static_cast<std::uint64_t>(v), planned.grasp.id});
                absl::StatusOr<ShakeResult> result = simulator.Run(*prepared, planned.grasp, options.gripper, shake);
                if (!result.ok()) {
                  errors[i] = result.status();
                  continue;
                }
                row.success_rate = result->success_rate;
                row.success = result->success_rate >= options.success_threshold;
              }
            },
            /*min_per_thread=*/1);
        for (const absl::Status& e : errors) {
          if (!e.ok()) return absl::Status(e.code(), absl::StrCat(name, " view ", v, ": ", e.message()));
        }
        for (const Row& row : rows) {
          csv.Write(row);
          ++summary.labelled;
          summary.successes += row.success ? 1 : 0;
          for (int t = 0; t < kNumTasks; ++t) {
            summary.applicable[t] += row.labels[t] >= 0 ? 1 : 0;
            summary.positives[t] += row.labels[t] == 1 ? 1 : 0;
          }
        }
        object_json["views"].push_back(nlohmann::json{{"view", v},
                                        {"cloud", cloud_file},
                                        {"camera", PoseJson(camera.R_WC, camera.p_WC)},
                                        {"points", cloud.size()},
                                        {"object_points", rendered->num_object_points},
                                        {"candidates", plan->candidates_synthesized},
                                        {"collision_free", plan->grasps.size()},
                                        {"rejected",
                                         {{"cloud_collision", plan->rejected_cloud_collision},
                                          {"scene_collision", plan->rejected_scene_collision},
                                          {"too_wide", plan->rejected_too_wide},
                                          {"empty_closing_region", plan->rejected_empty}}},
                                        {"prepared_points", plan->preprocess.after_downsample},
                                        {"labelled", rows.size()}});
        if (!all_labels.empty()) {  // how rare each task's positives are among the candidates
          nlohmann::json available = nlohmann::json::object();
          for (int t = 0; t < kNumTasks; ++t) {
            available[std::string(TaskName(AllTasks()[t]))] =
                std::count_if(all_labels.begin(), all_labels.end(), [t](const TaskLabelRow& l) { return l[t] == 1; });
          }
          object_json["views"].back()["teacher_positive_candidates"] = std::move(available);
        }
        // Views with fewer collision-free grasps than asked still count as done.
        done += static_cast<std::size_t>(options.grasps_per_view);
        if (progress) progress(done, total);
      }
      objects_json.push_back(std::move(object_json));
    }
  }
  if (absl::Status s = csv.Close(); !s.ok()) return s;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  nlohmann::json tasks = nlohmann::json::array();
  for (int t = 0; t < kNumTasks; ++t) {
    tasks.push_back(nlohmann::json{{"task", TaskStr(AllTasks()[t])},
                     {"applicable", summary.applicable[t]},
                     {"positive", summary.positives[t]},
                     {"train_csv", absl::StrCat("train/", TaskStr(AllTasks()[t]), ".csv")}});
  }
  nlohmann::json classes = nlohmann::json::array();
  for (ObjectClass c : options.classes) classes.push_back(ClassStr(c));
  nlohmann::json manifest = {
      {"format", "graspd-dataset/1"},
      {"seed", options.seed},
      {"frame", "world: the table is z = 0, objects rest on it at the origin"},
      {"options",
       {{"classes", classes},
        {"objects_per_class", options.objects_per_class},
        {"views_per_object", options.views_per_object},
        {"candidates_per_view", options.candidates_per_view},
        {"grasps_per_view", options.grasps_per_view},
        {"task_positives_per_view", options.task_positives_per_view},
        {"shake_trials", options.shake_trials},
        {"success_threshold", options.success_threshold},
        {"depth_noise_m", options.depth_noise_m},
        {"image", {options.intrinsics.width, options.intrinsics.height}},
        {"gripper", options.gripper.name}}},
      {"counts",
       {{"objects", summary.objects},
        {"views", summary.views},
        {"candidates", summary.candidates},
        {"collision_free", summary.collision_free},
        {"labelled", summary.labelled},
        {"successes", summary.successes}}},
      {"tasks", tasks},
      {"files", {{"grasps", "grasps.csv"}, {"success_csv", "train/success.csv"}}},
      {"feature_names", grasp::FeatureNames()},
      {"metric_names", grasp::QualityMetricNames()},
      {"objects", objects_json}};
  // Only when there are any, so that the manifests of earlier data sets (models/zoo's
  // DATA_MANIFEST.json) regenerate unchanged.
  if (summary.views_skipped > 0) manifest["counts"]["views_skipped"] = summary.views_skipped;
  manifest["options"]["plane_weak_quantile"] = options.plane_weak_quantile;
  if (options.random_yaw) {
    manifest["options"]["random_yaw"] = true;
    manifest["frame"] = "world: the table is z = 0; each object rests on it near the origin, turned by its yaw_rad";
  }
  std::ofstream out(dir / "manifest.json");
  out << manifest.dump(2) << "\n";
  out.close();
  if (out.fail()) return absl::InternalError(absl::StrCat("cannot write '", (dir / "manifest.json").string(), "'"));
  return summary;
}

}  // namespace graspd::sim
