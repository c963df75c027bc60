// The data generator end to end on a small configuration: files, counts, labels, and
// reproducibility (same seed -> identical bytes, whatever the thread count).

#include "sim/datagen/dataset_generator.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
#include "sim/datagen/grasp_sampling.h"
#include "sim/objects/mesh_io.h"
#include "sim/teacher/task_teacher.h"

namespace graspd::sim {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string line; std::getline(s, line);) out.push_back(line);
  return out;
}

DatasetOptions Small(std::uint64_t seed, int threads) {
  DatasetOptions o;
  o.seed = seed;
  o.classes = {ObjectClass::kMug, ObjectClass::kKnife};
  o.objects_per_class = 1;
  o.views_per_object = 1;
  o.candidates_per_view = 150;
  o.grasps_per_view = 3;
  o.shake_trials = 2;
  o.threads = threads;
  o.intrinsics = CameraIntrinsics::KinectLike(160, 120);
  return o;
}

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/graspd_datagen_" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(DatasetGeneratorTest, WritesConsistentFilesAndLabels) {
  const std::string dir = TempDir("a");
  std::size_t last_done = 0, calls = 0;
  absl::StatusOr<DatasetSummary> s = GenerateDataset(Small(5, 2), dir, [&](std::size_t done, std::size_t total) {
    EXPECT_GT(done, last_done);
    EXPECT_EQ(total, 6u);
    last_done = done;
    ++calls;
  });
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(calls, 2u);
  EXPECT_EQ(s->objects, 2);
  EXPECT_EQ(s->views, 2);
  EXPECT_GT(s->collision_free, 0u);
  EXPECT_LE(s->labelled, 6u);
  EXPECT_GT(s->labelled, 0u);

  const std::vector<std::string> rows = Lines(Slurp(std::filesystem::path(dir) / "grasps.csv"));
  ASSERT_EQ(rows.size(), s->labelled + 1);  // header + rows
  const std::size_t columns = 14 + kNumTasks + 2 + grasp::FeatureNames().size() + grasp::QualityMetricNames().size();
  for (const std::string& r : rows) EXPECT_EQ(static_cast<std::size_t>(std::count(r.begin(), r.end(), ',')) + 1, columns);
  EXPECT_THAT(rows[0], ::testing::StartsWith("object,class,object_seed,view,grasp_id"));

  // Tool use applies to the knife only, never to the mug; per-task CSVs hold the applicable rows.
  const std::size_t tool_use = static_cast<std::size_t>(Task::kToolUse);
  std::size_t knife_rows = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) knife_rows += rows[i].find(",knife,") != std::string::npos;
  EXPECT_EQ(s->applicable[tool_use], knife_rows);
  EXPECT_EQ(Lines(Slurp(std::filesystem::path(dir) / "train" / "tool_use.csv")).size(), knife_rows + 1);
  // success.csv: every labelled grasp, in grasps.csv's order, with its object's index for
  // object-grouped GP selection (graspctl train --gp-csv --group object_index).
  const std::vector<std::string> success = Lines(Slurp(std::filesystem::path(dir) / "train" / "success.csv"));
  ASSERT_EQ(success.size(), s->labelled + 1);
  EXPECT_THAT(success[0], ::testing::EndsWith(",success,object_index"));
  for (std::size_t i = 1; i < success.size(); ++i) {
    const std::vector<std::string> cells = absl::StrSplit(success[i], ',');
    ASSERT_EQ(cells.size(), grasp::QualityMetricNames().size() + 2) << success[i];
    const std::string object = std::vector<std::string>(absl::StrSplit(rows[i], ','))[0];  // "o<index>"
    EXPECT_EQ("o" + cells.back(), object) << "row " << i;
  }

  const nlohmann::json manifest = nlohmann::json::parse(Slurp(std::filesystem::path(dir) / "manifest.json"));
  EXPECT_EQ(manifest["counts"]["labelled"], s->labelled);
  EXPECT_EQ(manifest["objects"].size(), 2u);
  for (const auto& object : manifest["objects"]) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / object["mesh"].get<std::string>()));
    for (const auto& view : object["views"]) {
      absl::StatusOr<grasp::PointCloud> cloud =
          grasp::ReadCloudFile((std::filesystem::path(dir) / view["cloud"].get<std::string>()).string());
      ASSERT_TRUE(cloud.ok()) << cloud.status();
      EXPECT_EQ(cloud->size(), view["points"].get<std::size_t>());
    }
  }
}

// A pen 9.4 mm tall (seed 127's first pen) lies inside the 10 mm table band: on view 0 plane
// removal leaves no point, so graspd would refuse the cloud (INVALID_ARGUMENT). That view is
// skipped and listed with the reason; the other view is labelled as usual.
TEST(DatasetGeneratorTest, ViewsTheRequestPathRefusesAreSkippedAndListed) {
  const std::string dir = TempDir("skip");
  DatasetOptions o;
  o.seed = 127;
  o.classes = {ObjectClass::kPen};
  o.objects_per_class = 1;
  o.views_per_object = 2;
  o.candidates_per_view = 100;
  o.grasps_per_view = 2;
  o.shake_trials = 1;
  std::vector<std::pair<std::size_t, std::size_t>> progress;
  absl::StatusOr<DatasetSummary> s =
      GenerateDataset(o, dir, [&](std::size_t done, std::size_t total) { progress.emplace_back(done, total); });
  ASSERT_TRUE(s.ok()) << s.status();
  // The skipped view counts as done: the progress ends at its total (2 views x 2 grasps).
  ASSERT_EQ(progress.size(), 2u);
  EXPECT_EQ(progress[0], std::make_pair(std::size_t{2}, std::size_t{4}));
  EXPECT_EQ(progress[1], std::make_pair(std::size_t{4}, std::size_t{4}));
  EXPECT_EQ(s->views_skipped, 1);
  EXPECT_EQ(s->views, 1);
  EXPECT_GT(s->labelled, 0u);
  const std::filesystem::path root(dir);
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(root / "manifest.json"));
  EXPECT_EQ(manifest["counts"]["views_skipped"], 1);
  const nlohmann::json& object = manifest["objects"][0];
  ASSERT_EQ(object["skipped_views"].size(), 1u);
  EXPECT_EQ(object["skipped_views"][0]["view"], 0);
  EXPECT_THAT(object["skipped_views"][0]["reason"].get<std::string>(),
              ::testing::HasSubstr("no points left after removing the table plane"));
  ASSERT_EQ(object["views"].size(), 1u);
  EXPECT_EQ(object["views"][0]["view"], 1);
  EXPECT_FALSE(std::filesystem::exists(root / "clouds" / "o0_v0.pcd"));
  EXPECT_TRUE(std::filesystem::exists(root / "clouds" / "o0_v1.pcd"));
  const std::vector<std::string> rows = Lines(Slurp(root / "grasps.csv"));
  ASSERT_EQ(rows.size(), s->labelled + 1);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const std::vector<std::string> cells = absl::StrSplit(rows[i], ',');
    EXPECT_EQ(cells[3], "1") << rows[i];  // the view column: every labelled grasp is from view 1
  }
}

TEST(DatasetGeneratorTest, SameSeedSameBytesOnAnyThreadCount) {
  const std::string a = TempDir("seed_a"), b = TempDir("seed_b"), c = TempDir("seed_c");
  ASSERT_TRUE(GenerateDataset(Small(9, 1), a).ok());
  ASSERT_TRUE(GenerateDataset(Small(9, 2), b).ok());
  ASSERT_TRUE(GenerateDataset(Small(10, 2), c).ok());
  for (const char* f : {"grasps.csv", "manifest.json", "train/success.csv", "clouds/o0_v0.pcd", "meshes/o1.ply"}) {
    EXPECT_EQ(Slurp(std::filesystem::path(a) / f), Slurp(std::filesystem::path(b) / f)) << f;
  }
  EXPECT_NE(Slurp(std::filesystem::path(a) / "grasps.csv"), Slurp(std::filesystem::path(c) / "grasps.csv"));
}

// --random-yaw turns each whole object about the vertical through its centre: the mesh file is
// the unturned one rotated (z kept: it still rests on the table), the mass and the teacher's
// task set do not change, each object draws its own yaw, and the same seed gives the same bytes.
TEST(DatasetGeneratorTest, RandomYawTurnsEachObjectAboutTheVertical) {
  const std::string plain = TempDir("yaw_off"), turned = TempDir("yaw_on"), again = TempDir("yaw_again");
  DatasetOptions o = Small(21, 2);
  o.grasps_per_view = 1;
  o.shake_trials = 1;
  ASSERT_TRUE(GenerateDataset(o, plain).ok());
  o.random_yaw = true;
  ASSERT_TRUE(GenerateDataset(o, turned).ok());
  ASSERT_TRUE(GenerateDataset(o, again).ok());
  const std::filesystem::path a(plain), b(turned);
  const nlohmann::json ma = nlohmann::json::parse(Slurp(a / "manifest.json"));
  const nlohmann::json mb = nlohmann::json::parse(Slurp(b / "manifest.json"));
  EXPECT_FALSE(ma["objects"][0].contains("yaw_rad"));
  EXPECT_FALSE(ma["options"].contains("random_yaw"));
  EXPECT_EQ(mb["options"]["random_yaw"], true);
  ASSERT_EQ(mb["objects"].size(), 2u);
  std::vector<double> yaws;
  for (int i = 0; i < 2; ++i) {
    const double yaw = mb["objects"][i]["yaw_rad"].get<double>();
    ASSERT_GE(yaw, 0.0);
    ASSERT_LT(yaw, 2.0 * M_PI);
    yaws.push_back(yaw);
    EXPECT_NEAR(mb["objects"][i]["mass_kg"].get<double>(), ma["objects"][i]["mass_kg"].get<double>(), 1e-9);
    const std::string mesh = absl::StrCat("meshes/o", i, ".ply");
    absl::StatusOr<LabelledMesh> m0 = ReadMeshFile((a / mesh).string()), m1 = ReadMeshFile((b / mesh).string());
    ASSERT_TRUE(m0.ok() && m1.ok());
    ASSERT_EQ(m0->mesh.vertices.size(), m1->mesh.vertices.size());
    Eigen::Vector3d c = MeshBounds(m0->mesh).center();
    c.z() = 0.0;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    double worst = 0.0;
    for (std::size_t v = 0; v < m0->mesh.vertices.size(); ++v) {
      worst = std::max(worst, (c + R * (m0->mesh.vertices[v] - c) - m1->mesh.vertices[v]).norm());
    }
    EXPECT_LT(worst, 1e-12) << mesh;
    ASSERT_EQ(m0->openings.size(), m1->openings.size());
    for (std::size_t k = 0; k < m0->openings.size(); ++k) {
      EXPECT_LT((c + R * (m0->openings[k].center - c) - m1->openings[k].center).norm(), 1e-12);
    }
  }
  EXPECT_NE(yaws[0], yaws[1]);
  for (const char* f : {"grasps.csv", "manifest.json", "clouds/o0_v0.pcd"}) {
    EXPECT_EQ(Slurp(b / f), Slurp(std::filesystem::path(again) / f)) << f;
  }
  EXPECT_NE(Slurp(a / "clouds/o1_v0.pcd"), Slurp(b / "clouds/o1_v0.pcd"));
}

// PickLabelledGrasps: candidate i's labels; tasks in AllTasks() order (pouring, handover,
// tool_use, lift_up, cap).
TEST(PickLabelledGraspsTest, WithoutQuotaIsTheFirstCountOfTheOrderSorted) {
  const std::vector<std::size_t> order = {4, 1, 3, 0, 2};
  EXPECT_EQ(PickLabelledGrasps(order, {}, 3, 0), (std::vector<std::size_t>{1, 3, 4}));
  EXPECT_EQ(PickLabelledGrasps(order, {}, 3, 2), (std::vector<std::size_t>{1, 3, 4}));  // no labels: uniform
  EXPECT_EQ(PickLabelledGrasps(order, {}, 9, 0), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
}

TEST(PickLabelledGraspsTest, TakesEachTasksPositivesFirstAlongTheOrder) {
  std::vector<TaskLabelRow> labels(6, TaskLabelRow{0, 0, -1, 0, 0});
  labels[5][4] = 1;  // the only cap positive, last in the order
  labels[2][4] = 0;
  labels[0][0] = labels[3][0] = labels[1][0] = 1;  // pouring positives: order 3, 1, 0
  const std::vector<std::size_t> order = {3, 4, 1, 2, 0, 5};
  // 2 pouring positives (3, 1), the cap positive (5), then the order's first unpicked (4).
  EXPECT_EQ(PickLabelledGrasps(order, labels, 4, 2), (std::vector<std::size_t>{1, 3, 4, 5}));
  // Uniform: the first 4 of the order, no cap positive.
  EXPECT_EQ(PickLabelledGrasps(order, labels, 4, 0), (std::vector<std::size_t>{1, 2, 3, 4}));
  // The count bounds the quota picks too.
  EXPECT_EQ(PickLabelledGrasps(order, labels, 1, 2), (std::vector<std::size_t>{3}));
  // A candidate positive for two tasks is picked once and counts for the first task that takes
  // it: 3 is pouring's, so cap takes 5, and the fill takes 4.
  labels[3][4] = 1;
  EXPECT_EQ(PickLabelledGrasps(order, labels, 3, 1), (std::vector<std::size_t>{3, 4, 5}));
}

TEST(DatasetGeneratorTest, TaskPositivesQuotaGivesTheCapDemonstrations) {
  // The cap is a small part: few of a bottle's collision-free candidates grasp it. The quota
  // labels every one of them up to 2 per view, where the uniform sample of 8 finds them by luck.
  DatasetOptions uniform = Small(3, 2);
  uniform.classes = {ObjectClass::kBottle};
  uniform.objects_per_class = 2;
  uniform.candidates_per_view = 300;
  uniform.intrinsics = CameraIntrinsics{};
  uniform.grasps_per_view = 8;  // two rounds of the bottle's four tasks
  uniform.shake_trials = 1;
  DatasetOptions quota = uniform;
  quota.task_positives_per_view = 2;
  absl::StatusOr<DatasetSummary> a = GenerateDataset(uniform, TempDir("uniform"));
  const std::string quota_dir = TempDir("quota");
  absl::StatusOr<DatasetSummary> b = GenerateDataset(quota, quota_dir);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  const std::size_t cap = static_cast<std::size_t>(Task::kCap);
  EXPECT_EQ(a->labelled, b->labelled);  // the same number of shake-tested grasps
  EXPECT_GE(b->positives[cap], a->positives[cap]);
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(std::filesystem::path(quota_dir) / "manifest.json"));
  EXPECT_EQ(manifest["options"]["task_positives_per_view"], 2);
  // Per view: the labelled cap positives are at least min(2, the candidates the teacher calls cap).
  const std::vector<std::string> rows = Lines(Slurp(std::filesystem::path(quota_dir) / "train" / "cap.csv"));
  const std::vector<std::string> header = absl::StrSplit(rows[0], ',');
  const std::size_t label_col = std::find(header.begin(), header.end(), "label") - header.begin();
  ASSERT_LT(label_col, header.size());
  std::size_t available = 0, labelled = 0;
  for (const auto& object : manifest["objects"]) {
    for (const auto& view : object["views"]) {
      available += std::min<std::size_t>(2, view["teacher_positive_candidates"]["cap"].get<std::size_t>());
    }
  }
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const std::vector<std::string> cells = absl::StrSplit(rows[i], ',');
    labelled += cells[label_col] == "1";
  }
  EXPECT_EQ(labelled, b->positives[cap]);
  EXPECT_GE(labelled, available);
  EXPECT_GT(available, 0u);  // the scene has cap grasps at all (else the test shows nothing)
}

TEST(DatasetGeneratorTest, RejectsBadOptions) {
  DatasetOptions o = Small(1, 1);
  o.grasps_per_view = 0;
  const absl::Status s = GenerateDataset(o, TempDir("bad")).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), ::testing::HasSubstr("grasps_per_view=0"));
  o = Small(1, 1);
  o.success_threshold = 1.5;
  EXPECT_THAT(std::string(GenerateDataset(o, TempDir("bad2")).status().message()),
              ::testing::HasSubstr("success_threshold must be in (0, 1], got 1.5"));
  o = Small(1, 1);
  o.task_positives_per_view = 4;
  EXPECT_THAT(std::string(GenerateDataset(o, TempDir("bad3")).status().message()),
              ::testing::HasSubstr("task_positives_per_view must be in [0, grasps_per_view = 3], got 4"));
}

}  // namespace
}  // namespace graspd::sim
