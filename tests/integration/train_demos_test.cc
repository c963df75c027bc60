// graspctl train --demos (issue 3 mode b): demonstration clouds + grasps -> features and metrics
// by the core. Each row must equal the core's own EvaluateGrasps of its cloud and grasp.
#include "client/train_demos.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "grasp/io/cloud_io.h"
#include "grasp/pipeline.h"

namespace graspd::client {
namespace {

using ::testing::HasSubstr;

grasp::PointCloud Finite(const grasp::PointCloud& in) {
  grasp::PointCloud out = in;
  out.points.clear();
  out.normals.clear();
  out.rgb.clear();
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    if (!in.points[i].allFinite()) continue;
    out.points.push_back(in.points[i]);
    if (in.has_normals()) out.normals.push_back(in.normals[i]);
    if (in.has_rgb()) out.rgb.push_back(in.rgb[i]);
  }
  return out;
}

// Full precision, so the file's pose is exactly the grasp's (see RoundTripped).
std::string PoseCells(const grasp::Grasp& g) {
  const Eigen::Quaterniond q(g.rotation);
  return absl::StrFormat("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", g.position.x(), g.position.y(),
                         g.position.z(), q.x(), q.y(), q.z(), q.w(), g.width_m);
}

// The grasp as the reader rebuilds it from its quaternion.
grasp::Grasp RoundTripped(grasp::Grasp g) {
  g.rotation = Eigen::Quaterniond(g.rotation).normalized().toRotationMatrix();
  return g;
}

class TrainDemosTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test and process: ctest runs the cases of this binary in parallel.
    dir_ = ::testing::TempDir() + "/graspd_demos_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() +
           "_" + std::to_string(getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    for (const char* name : {"krylon.pcd", "table_mug.pcd"}) {
      std::filesystem::copy_file(std::string(GRASPD_TEST_DATA_DIR) + "/" + name, dir_ + "/" + name);
      absl::StatusOr<grasp::PointCloud> cloud = grasp::ReadCloudFile(dir_ + "/" + name);
      ASSERT_TRUE(cloud.ok()) << cloud.status();
      clouds_.push_back(Finite(*cloud));
      grasp::PlanOptions o;
      o.max_grasps = 4;
      o.synthesis.num_candidates = 200;
      // Any four grasps will do. table_mug.pcd is the whole scene with its table kept, and the
      // space the table top hides (everything under it) is an obstacle by default, which leaves
      // no collision-free candidate among these 200.
      o.collision.occluded_as_obstacle = false;
      absl::StatusOr<grasp::PlanResult> plan = grasp::PlanGrasps(clouds_.back(), grasp::Scene{}, spec_, o);
      ASSERT_TRUE(plan.ok()) << plan.status();
      ASSERT_EQ(plan->grasps.size(), 4u);
      std::vector<grasp::Grasp> g;
      for (const auto& p : plan->grasps) g.push_back(RoundTripped(p.grasp));
      grasps_.push_back(g);
    }
  }
  // Rows interleave the two clouds; row 2 has no label (skipped).
  void WriteCsv(const std::string& header_extra = "", const std::string& bad_row = "") {
    std::ofstream csv(dir_ + "/grasps.csv");
    csv << "note,cloud,px,py,pz,qx,qy,qz,qw,width_m,label,success" << header_extra << "\n";
    const char* names[] = {"krylon.pcd", "table_mug.pcd"};
    for (int i = 0; i < 8; ++i) {
      const int c = i % 2, j = i / 2;
      const std::string label = i == 2 ? "" : std::to_string(i % 3 == 0 ? 1 : 0);
      csv << "row" << i << "," << names[c] << "," << PoseCells(grasps_[c][j]) << "," << label << "," << (i % 2) << "\n";
    }
    if (!bad_row.empty()) csv << bad_row << "\n";
  }
  std::string dir_;
  grasp::GripperSpec spec_;
  std::vector<grasp::PointCloud> clouds_;
  std::vector<std::vector<grasp::Grasp>> grasps_;
};

TEST_F(TrainDemosTest, RowsAreTheCoresFeaturesAndMetricsOfTheirCloudAndGrasp) {
  WriteCsv();
  DemoDirOptions options;
  options.seed = 4;
  DemoDirSummary summary;
  absl::StatusOr<models::TrainingSet> data = TrainingSetFromDemoDir(dir_, options, &summary);
  ASSERT_TRUE(data.ok()) << data.status();
  EXPECT_EQ(summary.rows, 7u);
  EXPECT_EQ(summary.skipped, 1u);
  EXPECT_EQ(summary.clouds, 2u);
  ASSERT_EQ(data->features.rows(), 7);
  ASSERT_EQ(data->metrics.rows(), 7);
  EXPECT_EQ(data->feature_names, grasp::FeatureNames());
  EXPECT_EQ(data->metric_names, grasp::QualityMetricNames());
  // Direct evaluation per cloud with the same options.
  grasp::PlanOptions o;
  o.preprocess.seed = options.seed;
  o.features.seed = options.seed;
  std::vector<grasp::EvaluateResult> direct;
  for (int c = 0; c < 2; ++c) {
    absl::StatusOr<grasp::EvaluateResult> r = grasp::EvaluateGrasps(clouds_[c], grasp::Scene{}, spec_, grasps_[c], o);
    ASSERT_TRUE(r.ok()) << r.status();
    direct.push_back(*r);
  }
  // Output order: the rows of the first cloud (krylon: csv rows 0, 4, 6), then table_mug (1, 3, 5, 7).
  const std::vector<std::pair<int, int>> expected = {{0, 0}, {0, 2}, {0, 3}, {1, 0}, {1, 1}, {1, 2}, {1, 3}};
  const std::vector<int> labels = {1, 0, 1, 0, 1, 0, 0};
  for (int r = 0; r < 7; ++r) {
    const auto [c, j] = expected[r];
    EXPECT_TRUE(data->features.row(r).isApprox(direct[c].features.row(j), 1e-12)) << r;
    EXPECT_TRUE(data->metrics.row(r).isApprox(direct[c].metrics.row(j), 1e-12)) << r;
    EXPECT_EQ(data->task_labels[r], labels[r]) << r;
    EXPECT_EQ(data->success_labels[r], c) << r;
  }
}

TEST_F(TrainDemosTest, BadFilesNameTheLineAndColumn) {
  WriteCsv("", "row9,krylon.pcd,0,0,0,0,0,0,2,0.05,1,1");  // |q| = 2
  auto status = TrainingSetFromDemoDir(dir_, {}).status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("line 10"));
  EXPECT_THAT(status.message(), HasSubstr("quaternion norm 2"));
  WriteCsv("", "row9,krylon.pcd,0,0,zero,0,0,0,1,0.05,1,1");
  status = TrainingSetFromDemoDir(dir_, {}).status();
  EXPECT_THAT(status.message(), HasSubstr("line 10 column 5 (pz): 'zero'"));
  WriteCsv("", "row9,krylon.pcd,0,0,0,0,0,0,1,0.05,2,1");
  status = TrainingSetFromDemoDir(dir_, {}).status();
  EXPECT_THAT(status.message(), HasSubstr("label 2 is not 0 or 1"));
  WriteCsv("", "row9,missing.pcd,0,0,0,0,0,0,1,0.05,1,1");
  status = TrainingSetFromDemoDir(dir_, {}).status();
  EXPECT_THAT(status.message(), HasSubstr("line 10"));
  EXPECT_THAT(status.message(), HasSubstr("missing.pcd"));
  DemoDirOptions other;
  other.label_column = "label_pouring";
  status = TrainingSetFromDemoDir(dir_, other).status();
  EXPECT_THAT(status.message(), HasSubstr("no column 'label_pouring'"));
  EXPECT_EQ(TrainingSetFromDemoDir(dir_ + "/nowhere", {}).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace graspd::client
