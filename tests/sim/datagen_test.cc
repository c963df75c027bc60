// The data generator end to end on a small configuration: files, counts, labels, and
// reproducibility (same seed -> identical bytes, whatever the thread count).

#include "sim/datagen/dataset_generator.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/features/feature_extractor.h"
#include "grasp/io/cloud_io.h"
#include "grasp/metrics/quality_metrics.h"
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
  EXPECT_EQ(Lines(Slurp(std::filesystem::path(dir) / "train" / "success.csv")).size(), s->labelled + 1);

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
}

}  // namespace
}  // namespace graspd::sim
