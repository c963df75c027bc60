// ScoreGrasps / EvaluateGrasps on the real test clouds, through the real stub.

#include <cmath>
#include <random>
#include <set>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "client/cloud_convert.h"
#include "grasp/cloud/prepared_cloud.h"
#include "grasp/features/feature_extractor.h"
#include "grasp/gripper.h"
#include "grasp/metrics/quality_metrics.h"
#include "grasp/synthesis/duplicates.h"
#include "server/convert.h"
#include "server/planner_calls.h"
#include "tests/integration/test_server.h"
#include "tests/util/analytic_clouds.h"

namespace graspd::testing {
namespace {

using ::testing::HasSubstr;

class ScoreGraspsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new TestServer(TestServer::Start());
    krylon_ = new grasp::PointCloud(LoadCoreCloud("krylon.pcd"));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete krylon_;
  }

  static grasp::v1::ScoreGraspsRequest KrylonRequest(std::uint64_t seed = 7) {
    grasp::v1::ScoreGraspsRequest request;
    *request.mutable_cloud() = PackedCloud(*krylon_);
    request.set_seed(seed);
    request.set_num_candidates(300);
    request.set_max_grasps(20);
    return request;
  }

  static grasp::v1::ScoreGraspsResponse Score(const grasp::v1::ScoreGraspsRequest& request) {
    grasp::v1::ScoreGraspsResponse response;
    auto context = Context();
    const grpc::Status status = server_->planner->ScoreGrasps(context.get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_code() << ": " << status.error_message();
    return response;
  }

  static TestServer* server_;
  static grasp::PointCloud* krylon_;
};
TestServer* ScoreGraspsTest::server_ = nullptr;
grasp::PointCloud* ScoreGraspsTest::krylon_ = nullptr;

// Serialized response without the (wall-clock) timings.
std::string WithoutTimings(grasp::v1::ScoreGraspsResponse response) {
  response.clear_timings();
  std::string bytes;
  google::protobuf::io::StringOutputStream stream(&bytes);
  google::protobuf::io::CodedOutputStream coded(&stream);
  coded.SetSerializationDeterministic(true);
  response.SerializeToCodedStream(&coded);
  coded.Trim();
  return bytes;
}

Eigen::Vector3d V(const grasp::v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

// A request whose candidates leave fewer than the server's min_collision_free (20) gets further
// synthesis rounds of the same size (up to 4 by default), continuing the seeded plane sequence.
TEST_F(ScoreGraspsTest, FewCollisionFreeCandidatesGetFurtherSynthesisRounds) {
  grasp::v1::ScoreGraspsRequest request = KrylonRequest();
  request.set_num_candidates(40);
  request.set_max_grasps(100);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_GT(r.counts().synthesized(), 40u);   // more than one round of 40
  EXPECT_LE(r.counts().synthesized(), 160u);  // at most 4 rounds
  std::set<std::uint32_t> ids;
  for (const grasp::v1::Grasp& g : r.grasps()) {
    EXPECT_TRUE(ids.insert(g.id()).second) << "duplicate id " << g.id();
    EXPECT_LT(g.id(), 160u);
  }
  ASSERT_FALSE(ids.empty());
  EXPECT_GE(*ids.rbegin(), 40u) << "no grasp from a later round; synthesized " << r.counts().synthesized() << " returned " << r.grasps_size() << " ids " << ::testing::PrintToString(ids);
  // Same seed, same answer.
  const grasp::v1::ScoreGraspsResponse again = Score(request);
  ASSERT_EQ(again.grasps_size(), r.grasps_size());
  for (int i = 0; i < r.grasps_size(); ++i) EXPECT_EQ(again.grasps(i).id(), r.grasps(i).id());
}

TEST_F(ScoreGraspsTest, KrylonGivesWellFormedCollisionFreeGrasps) {
  const grasp::v1::ScoreGraspsResponse r = Score(KrylonRequest());
  ASSERT_GT(r.grasps_size(), 0) << r.empty_reason();
  EXPECT_LE(r.grasps_size(), 20);
  EXPECT_EQ(r.frame_id(), "camera");
  EXPECT_TRUE(r.empty_reason().empty());
  EXPECT_EQ(r.seed(), 7u);

  // The gripper spec used is the default one, every dimension.
  const grasp::GripperSpec expected;
  const grasp::GripperSpec used = server::FromProto(r.gripper());
  EXPECT_EQ(used.name, "parallel_jaw_85");
  EXPECT_EQ(used.max_width_m, expected.max_width_m);
  EXPECT_EQ(used.min_width_m, expected.min_width_m);
  EXPECT_EQ(used.finger_width_m, expected.finger_width_m);
  EXPECT_EQ(used.finger_length_m, expected.finger_length_m);
  EXPECT_EQ(used.finger_thickness_m, expected.finger_thickness_m);
  EXPECT_EQ(used.palm_depth_m, expected.palm_depth_m);
  EXPECT_EQ(used.pre_grasp_distance_m, expected.pre_grasp_distance_m);
  EXPECT_EQ(used.max_grip_force_n, expected.max_grip_force_n);

  // Task-aware scores are absent, each with the documented reason; none is set to zero.
  ASSERT_EQ(r.absent_scores_size(), 5);
  std::set<std::string> absent;
  for (const auto& a : r.absent_scores()) {
    absent.insert(a.score());
    EXPECT_EQ(a.reason(), server::kNoTaskModelsReason);
  }
  EXPECT_EQ(absent, (std::set<std::string>{"knn_vote", "kde_log_likelihood", "p_success", "p_success_variance",
                                           "success_rank"}));

  const grasp::v1::CandidateCounts& c = r.counts();
  EXPECT_EQ(c.returned(), static_cast<unsigned>(r.grasps_size()));
  EXPECT_GE(c.synthesized(), c.rejected_cloud_collision() + c.rejected_scene_collision() + c.rejected_too_wide() +
                                 c.rejected_empty() + c.rejected_duplicate() + c.returned());
  EXPECT_EQ(r.preprocess().input_points(), krylon_->size());
  EXPECT_GT(r.preprocess().points_used(), 0u);

  std::set<std::uint32_t> ids;
  double previous_score = std::numeric_limits<double>::infinity();
  for (const grasp::v1::Grasp& g : r.grasps()) {
    EXPECT_TRUE(ids.insert(g.id()).second) << "duplicate id " << g.id();
    const auto& q = g.orientation();
    EXPECT_NEAR(std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w()), 1.0, 1e-9);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_GT(g.width_m(), 0.0);
    EXPECT_LE(g.width_m(), expected.max_width_m);
    // The reported axes are the columns of R(q), right-handed: closing x axis = approach.
    const Eigen::Matrix3d R = server::RotationFromProto(q);
    EXPECT_TRUE(R.col(0).isApprox(V(g.closing()), 1e-9));
    EXPECT_TRUE(R.col(1).isApprox(V(g.axis()), 1e-9));
    EXPECT_TRUE(R.col(2).isApprox(V(g.approach()), 1e-9));
    EXPECT_TRUE(V(g.closing()).cross(V(g.axis())).isApprox(V(g.approach()), 1e-9));
    // pre-grasp = position - d * approach
    EXPECT_DOUBLE_EQ(g.pre_grasp_distance_m(), expected.pre_grasp_distance_m);
    EXPECT_TRUE((V(g.pre_grasp_position()) - (V(g.position()) - g.pre_grasp_distance_m() * V(g.approach())))
                    .isZero(1e-12));
    // Ordered by the geometric score; no task-aware score is set.
    EXPECT_LE(g.scores().geometric_score(), previous_score);
    previous_score = g.scores().geometric_score();
    EXPECT_FALSE(g.scores().has_knn_vote());
    EXPECT_FALSE(g.scores().has_kde_log_likelihood());
    EXPECT_FALSE(g.scores().has_p_success());
    EXPECT_FALSE(g.scores().has_p_success_variance());
    EXPECT_EQ(g.features_size(), 0);
    EXPECT_EQ(g.metrics_size(), 0);
  }
}

TEST_F(ScoreGraspsTest, SameSeedGivesIdenticalBytes) {
  const std::string a = WithoutTimings(Score(KrylonRequest(42)));
  const std::string b = WithoutTimings(Score(KrylonRequest(42)));
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  // A different seed samples different planes, so the answer changes.
  EXPECT_NE(a, WithoutTimings(Score(KrylonRequest(43))));
}

TEST_F(ScoreGraspsTest, PointCloud2InputEqualsPackedInput) {
  grasp::v1::ScoreGraspsRequest packed = KrylonRequest(5);
  grasp::v1::ScoreGraspsRequest cloud2 = packed;
  client::EncodeCloud2(*krylon_, cloud2.mutable_cloud());
  ASSERT_TRUE(cloud2.cloud().has_cloud2());
  const std::string a = WithoutTimings(Score(packed));
  EXPECT_EQ(a, WithoutTimings(Score(cloud2)));

  // Same points padded into a 32-byte FLOAT64 layout with an extra ignored field.
  grasp::v1::ScoreGraspsRequest wide = packed;
  grasp::v1::PointCloud2* c = wide.mutable_cloud()->mutable_cloud2();
  const char* names[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    auto* f = c->add_fields();
    f->set_name(names[k]);
    f->set_offset(8 * k);
    f->set_datatype(grasp::v1::PointField::FLOAT64);
    f->set_count(1);
  }
  auto* intensity = c->add_fields();
  intensity->set_name("intensity");
  intensity->set_offset(24);
  intensity->set_datatype(grasp::v1::PointField::FLOAT32);
  c->set_point_step(32);
  c->set_width(static_cast<std::uint32_t>(krylon_->size()));
  c->set_height(1);
  c->set_row_step(32 * c->width());
  c->set_is_dense(true);
  std::string data(32 * krylon_->size(), '\0');
  for (std::size_t i = 0; i < krylon_->size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double v = krylon_->points[i][k];  // float → double → float is exact
      std::memcpy(&data[32 * i + 8 * k], &v, 8);
    }
  }
  c->set_data(data);
  EXPECT_EQ(a, WithoutTimings(Score(wide)));
}

TEST_F(ScoreGraspsTest, NonDensePointCloud2DropsNonFinitePoints) {
  grasp::v1::ScoreGraspsRequest request = KrylonRequest(5);
  grasp::PointCloud with_nan = *krylon_;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 10; ++i) with_nan.points.push_back({nan, nan, nan});
  client::EncodeCloud2(with_nan, request.mutable_cloud());
  request.mutable_cloud()->mutable_cloud2()->set_is_dense(false);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_EQ(r.preprocess().non_finite_removed(), 10u);
  EXPECT_EQ(r.preprocess().input_points(), krylon_->size() + 10);
  EXPECT_GT(r.grasps_size(), 0);
}

TEST_F(ScoreGraspsTest, FeaturesAndMetricsComeWithTheirNames) {
  grasp::v1::ScoreGraspsRequest request = KrylonRequest();
  request.set_max_grasps(3);
  request.set_return_features(true);
  request.set_return_metrics(true);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  ASSERT_GT(r.grasps_size(), 0);
  EXPECT_LE(r.grasps_size(), 3);
  ASSERT_EQ(r.feature_names_size(), static_cast<int>(grasp::FeatureNames().size()));
  const int num_metrics = static_cast<int>(grasp::QualityMetricNames().size());
  ASSERT_EQ(r.metric_names_size(), num_metrics);
  EXPECT_EQ(r.metric_names(0), grasp::QualityMetricNames()[0]);
  for (const grasp::v1::Grasp& g : r.grasps()) {
    EXPECT_EQ(g.features_size(), r.feature_names_size());
    EXPECT_EQ(g.metrics_size(), num_metrics);
    for (double f : g.features()) EXPECT_TRUE(std::isfinite(f));
  }
}

TEST_F(ScoreGraspsTest, TablePlaneObstacleIsNeverPenetrated) {
  // A plane through the cloud's centroid, normal toward the camera (-z in the camera frame):
  // every returned gripper box must stay on the camera side.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : krylon_->points) centroid += p.cast<double>();
  centroid /= static_cast<double>(krylon_->size());
  grasp::v1::ScoreGraspsRequest request = KrylonRequest(3);
  request.set_max_grasps(100);
  auto* table = request.mutable_scene()->mutable_table();
  table->mutable_normal()->set_z(-1.0);     // n = (0, 0, -1)
  table->set_offset(centroid.z());          // n . p + d = 0 at z = centroid.z
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_GT(r.counts().rejected_scene_collision(), 0u);
  const grasp::GripperSpec spec = server::FromProto(r.gripper());
  for (const grasp::v1::Grasp& g : r.grasps()) {
    grasp::Grasp core = server::GraspFromProto(g);
    const grasp::GripperBoxes boxes = grasp::MakeGripperBoxes(core, spec);
    for (const grasp::OrientedBox* box : {&boxes.left_finger, &boxes.right_finger, &boxes.palm}) {
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d s((corner & 1) ? 0.5 : -0.5, (corner & 2) ? 0.5 : -0.5, (corner & 4) ? 0.5 : -0.5);
        const Eigen::Vector3d p = box->center + box->rotation * s.cwiseProduct(box->size);
        EXPECT_LT(p.z(), centroid.z() + 1e-6) << "grasp " << g.id() << " box corner behind the table plane";
      }
    }
  }
}

TEST_F(ScoreGraspsTest, WorkspaceCropsPoints) {
  Eigen::Vector3f lo = krylon_->points[0], hi = krylon_->points[0];
  for (const auto& p : krylon_->points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  grasp::v1::ScoreGraspsRequest request = KrylonRequest();
  auto* ws = request.mutable_workspace();
  ws->mutable_min()->set_x(lo.x() - 1);
  ws->mutable_min()->set_y(lo.y() - 1);
  ws->mutable_min()->set_z(lo.z() - 1);
  ws->mutable_max()->set_x(hi.x() + 1);
  ws->mutable_max()->set_y(0.5 * (lo.y() + hi.y()));  // the lower half in y
  ws->mutable_max()->set_z(hi.z() + 1);
  std::size_t outside = 0;
  for (const auto& p : krylon_->points) outside += p.y() > 0.5 * (lo.y() + hi.y());
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_EQ(r.preprocess().outside_workspace_removed(), outside);
}

TEST_F(ScoreGraspsTest, EvaluateGraspsAgreesWithScoreGrasps) {
  const grasp::v1::ScoreGraspsResponse scored = Score(KrylonRequest(11));
  ASSERT_GT(scored.grasps_size(), 0);
  grasp::v1::EvaluateGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(*krylon_);
  request.set_seed(11);
  *request.mutable_grasps() = scored.grasps();
  // A grasp far from the object holds no point; one wider than the gripper opens.
  grasp::v1::Grasp far = scored.grasps(0);
  far.set_id(1000);
  far.mutable_position()->set_x(far.position().x() + 5.0);
  *request.add_grasps() = far;
  grasp::v1::Grasp wide = scored.grasps(0);
  wide.set_id(1001);
  wide.set_width_m(0.5);
  *request.add_grasps() = wide;
  // The first grasp pushed 3 cm further along its approach, into the object.
  grasp::v1::Grasp deeper = scored.grasps(0);
  deeper.set_id(1002);
  {
    const auto& q = deeper.orientation();
    const Eigen::Vector3d approach =
        Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix().col(2);
    deeper.mutable_position()->set_x(deeper.position().x() + 0.03 * approach.x());
    deeper.mutable_position()->set_y(deeper.position().y() + 0.03 * approach.y());
    deeper.mutable_position()->set_z(deeper.position().z() + 0.03 * approach.z());
  }
  *request.add_grasps() = deeper;
  request.set_return_metrics(true);

  grasp::v1::EvaluateGraspsResponse r;
  auto context = Context();
  const grpc::Status status = server_->planner->EvaluateGrasps(context.get(), request, &r);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(r.results_size(), scored.grasps_size() + 3);
  EXPECT_EQ(r.frame_id(), "camera");
  EXPECT_EQ(r.absent_scores_size(), 5);
  const int num_metrics = static_cast<int>(grasp::QualityMetricNames().size());
  EXPECT_EQ(r.metric_names_size(), num_metrics);
  for (int i = 0; i < scored.grasps_size(); ++i) {
    EXPECT_EQ(r.results(i).grasp().id(), scored.grasps(i).id());
    EXPECT_EQ(r.results(i).collision(), grasp::v1::COLLISION_FREE) << "grasp " << i;
    EXPECT_NEAR(r.results(i).grasp().scores().geometric_score(), scored.grasps(i).scores().geometric_score(), 1e-6);
    EXPECT_EQ(r.results(i).grasp().metrics_size(), num_metrics);
    // The same approach measures as the answer (same cloud, same preparation).
    const grasp::v1::GraspScores& e = r.results(i).grasp().scores();
    ASSERT_TRUE(e.has_occluded_fraction() && e.has_approach_clearance_m()) << "grasp " << i;
    EXPECT_NEAR(e.occluded_fraction(), scored.grasps(i).scores().occluded_fraction(), 1e-9) << "grasp " << i;
    EXPECT_NEAR(e.approach_clearance_m(), scored.grasps(i).scores().approach_clearance_m(), 1e-9) << "grasp " << i;
  }
  EXPECT_EQ(r.results(scored.grasps_size()).collision(), grasp::v1::EMPTY_CLOSING_REGION);
  EXPECT_EQ(r.results(scored.grasps_size() + 1).collision(), grasp::v1::TOO_WIDE);
  // Rejected grasps are measured too: 5 m away nothing is near the hand (the 2 cm cap); pushed
  // into the object, the hand has less room than where it was.
  EXPECT_DOUBLE_EQ(r.results(scored.grasps_size()).grasp().scores().approach_clearance_m(), 0.02);
  const grasp::v1::EvaluatedGrasp& pushed = r.results(scored.grasps_size() + 2);
  EXPECT_NE(pushed.collision(), grasp::v1::COLLISION_FREE);
  EXPECT_LT(pushed.grasp().scores().approach_clearance_m(), scored.grasps(0).scores().approach_clearance_m());
}

// Krylon tiled to one million points with sub-voxel jitter: 12 MB of xyz, far over gRPC's
// 4 MiB default receive limit.
grasp::PointCloud MillionPoints(const grasp::PointCloud& base) {
  grasp::PointCloud big;
  big.frame_id = base.frame_id;
  big.viewpoint = base.viewpoint;
  big.points.reserve(1'000'000);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> jitter(-0.0005f, 0.0005f);
  while (big.points.size() < 1'000'000) {
    for (const auto& p : base.points) {
      if (big.points.size() == 1'000'000) break;
      big.points.push_back(p + Eigen::Vector3f(jitter(rng), jitter(rng), jitter(rng)));
    }
  }
  return big;
}

TEST_F(ScoreGraspsTest, MillionPointCloudPassesTheMessageLimit) {
  grasp::v1::ScoreGraspsRequest request = KrylonRequest();
  *request.mutable_cloud() = PackedCloud(MillionPoints(*krylon_));
  ASSERT_EQ(request.cloud().packed().xyz().size(), 12'000'000u);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_EQ(r.preprocess().input_points(), 1'000'000u);
  EXPECT_GT(r.grasps_size(), 0);
}

TEST(ScoreGraspsCapTest, MillionPointCloudIsRejectedOnlyByALoweredPointCap) {
  server::ServerOptions options = TestOptions();
  options.limits.max_points = 999'999;
  TestServer t = TestServer::Start(options);
  ASSERT_NE(t.server, nullptr);
  grasp::PointCloud big;
  big.points.assign(1'000'000, Eigen::Vector3f(0.0f, 0.0f, 0.5f));
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(big);
  grasp::v1::ScoreGraspsResponse response;
  auto context = Context();
  const grpc::Status status = t.planner->ScoreGrasps(context.get(), request, &response);
  EXPECT_EQ(status.error_code(), grpc::RESOURCE_EXHAUSTED);
  // The server's point cap, not gRPC's message limit ("Received message larger than max").
  EXPECT_THAT(status.error_message(), HasSubstr("1000000 points, more than the server's max_points 999999"));
}

// An empty answer says what dropped the candidates. A 30 cm ball is wider than the 85 mm
// gripper opens in every cross-section; its tangent slices enclose nothing graspable either.
TEST_F(ScoreGraspsTest, EmptyAnswersCountWhatDroppedTheCandidates) {
  grasp::testutil::SurfaceOptions surface;
  surface.num_points = 6000;
  surface.visible_from = Eigen::Vector3d(0.0, 0.0, 1.0);
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(grasp::testutil::SampleSphere(0.15, surface));
  request.set_seed(3);
  request.set_num_candidates(200);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  ASSERT_EQ(r.grasps_size(), 0);
  const grasp::v1::CandidateCounts& c = r.counts();
  EXPECT_GT(c.rejected_too_wide(), 0u);
  EXPECT_EQ(c.synthesized(), c.rejected_cloud_collision() + c.rejected_scene_collision() + c.rejected_too_wide() +
                                 c.rejected_empty());
  // Every round of 200 (up to the server's 4) ran, since fewer than 20 candidates fit.
  EXPECT_EQ(c.synthesized(), 800u);
  EXPECT_EQ(r.empty_reason(),
            absl::StrCat("no candidate is collision-free: of the 800 candidates synthesized in 4 rounds: ",
                         c.rejected_cloud_collision(), " collide with the cloud, 0 with the scene, ",
                         c.rejected_too_wide(), " are wider than the gripper opens, ", c.rejected_empty(),
                         " have no points between the fingers"));
}

TEST_F(ScoreGraspsTest, TableMugWithPlaneRemoval) {
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_seed(2);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  request.mutable_preprocessing()->set_voxel_size_m(0.005);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  EXPECT_GT(r.preprocess().plane_removed(), 0u);
  ASSERT_TRUE(r.preprocess().has_removed_plane());
  EXPECT_NEAR(V(r.preprocess().removed_plane().normal()).norm(), 1.0, 1e-6);
  EXPECT_DOUBLE_EQ(r.preprocess().voxel_size_m(), 0.005);
  EXPECT_TRUE(r.grasps_size() > 0 || !r.empty_reason().empty());
}

// use_removed_plane_as_table: the plane RANSAC removed (normal toward the viewpoint) becomes the
// scene's table. Without it, candidates through the real mug's table pass (no table is known);
// with it, they are rejected, and every returned gripper box stays above the removed plane. A
// client's own table wins, and the option needs plane removal.
TEST_F(ScoreGraspsTest, RemovedPlaneAsTableKeepsTheGripperAboveIt) {
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(LoadCoreCloud("table_mug.pcd"));
  request.set_seed(1);
  request.set_max_grasps(100);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  const grasp::v1::ScoreGraspsResponse without = Score(request);
  EXPECT_EQ(without.counts().rejected_scene_collision(), 0u);

  request.mutable_preprocessing()->set_use_removed_plane_as_table(true);
  const grasp::v1::ScoreGraspsResponse with = Score(request);
  EXPECT_GT(with.counts().rejected_scene_collision(), 0u);
  ASSERT_GT(with.grasps_size(), 0) << with.empty_reason();
  ASSERT_TRUE(with.preprocess().has_removed_plane());
  grasp::Plane plane;
  plane.normal = V(with.preprocess().removed_plane().normal());
  plane.offset = with.preprocess().removed_plane().offset();
  EXPECT_GT(plane.SignedDistance(Eigen::Vector3d::Zero()), 0.0);  // the viewpoint is above it
  const grasp::GripperSpec spec = server::FromProto(with.gripper());
  for (const grasp::v1::Grasp& g : with.grasps()) {
    EXPECT_GE(grasp::LowestCornerDistance(grasp::MakeGripperBoxes(server::GraspFromProto(g), spec), plane), -1e-9)
        << "grasp " << g.id();
  }
  // Without the table, at least one collision-free candidate reached below the plane.
  int below = 0;
  for (const grasp::v1::Grasp& g : without.grasps()) {
    below += grasp::LowestCornerDistance(grasp::MakeGripperBoxes(server::GraspFromProto(g), spec), plane) < 0.0;
  }
  EXPECT_GT(below, 0);

  // The client's table (here 1 m below the removed one) takes precedence: nothing hits it.
  grasp::v1::ScoreGraspsRequest own = request;
  *own.mutable_scene()->mutable_table() = with.preprocess().removed_plane();
  own.mutable_scene()->mutable_table()->set_offset(plane.offset + 1.0);
  EXPECT_EQ(Score(own).counts().rejected_scene_collision(), 0u);

  request.mutable_preprocessing()->set_remove_table_plane(false);
  grasp::v1::ScoreGraspsResponse ignored;
  auto context = Context();
  const grpc::Status bad = server_->planner->ScoreGrasps(context.get(), request, &ignored);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(bad.error_message(), HasSubstr("use_removed_plane_as_table"));
}

// A flat box (60 x 20 x 12 mm, like the procedural pens and knives) on a table with 1 mm depth
// noise. The fixed band (plane_weak_quantile 0) keeps only what lies 10 mm above the plane; with
// the default hysteresis band the box's sides come back, and the summary says how many points
// the band kept and at what threshold. An unset field is the server's default: a server whose
// default is 0 answers as the fixed band. Values outside [0, 0.5) are refused, naming the value.
TEST_F(ScoreGraspsTest, PlaneWeakQuantileKeepsAFlatObjectsSides) {
  grasp::testutil::SurfaceOptions table_o;
  table_o.num_points = 20000;
  table_o.seed = 4;
  table_o.noise_stddev_m = 0.001;
  grasp::PointCloud scene = grasp::testutil::SamplePlanePatch(0.5, table_o);
  grasp::testutil::SurfaceOptions box_o;
  box_o.num_points = 3000;
  box_o.seed = 5;
  box_o.noise_stddev_m = 0.001;
  box_o.X_CO = Eigen::Translation3d(0, 0, 0.006);
  grasp::testutil::AppendCloud(grasp::testutil::SampleBox({0.06, 0.02, 0.012}, box_o), &scene);
  scene.viewpoint = {0.3f, 0.1f, 0.5f};
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(scene);
  request.set_seed(3);
  request.set_max_grasps(5);
  request.mutable_preprocessing()->set_remove_table_plane(true);
  request.mutable_preprocessing()->set_plane_weak_quantile(0.0);
  const grasp::v1::ScoreGraspsResponse fixed = Score(request);
  EXPECT_EQ(fixed.preprocess().plane_band_kept(), 0u);
  EXPECT_DOUBLE_EQ(fixed.preprocess().plane_weak_threshold_m(), 0.01);

  grasp::v1::ScoreGraspsRequest unset = request;
  unset.mutable_preprocessing()->clear_plane_weak_quantile();
  const grasp::v1::ScoreGraspsResponse band = Score(unset);
  EXPECT_GT(band.preprocess().plane_band_kept(), 100u);
  EXPECT_GT(band.preprocess().plane_weak_threshold_m(), 0.002);
  EXPECT_LT(band.preprocess().plane_weak_threshold_m(), 0.004);
  EXPECT_GT(band.preprocess().points_used(), 2 * fixed.preprocess().points_used())
      << band.preprocess().points_used() << " vs " << fixed.preprocess().points_used();

  request.mutable_preprocessing()->set_plane_weak_quantile(grasp::kDefaultPlaneWeakQuantile);
  EXPECT_EQ(WithoutTimings(Score(request)), WithoutTimings(band));

  server::ServerOptions options = TestOptions();
  options.defaults.plane_weak_quantile = 0.0;
  TestServer fixed_by_default = TestServer::Start(options);
  grasp::v1::ScoreGraspsResponse served;
  auto context = Context();
  ASSERT_TRUE(fixed_by_default.planner->ScoreGrasps(context.get(), unset, &served).ok());
  EXPECT_EQ(served.preprocess().plane_band_kept(), 0u);
  EXPECT_EQ(WithoutTimings(served), WithoutTimings(fixed));

  for (double bad : {0.5, -0.1, std::nan("")}) {
    request.mutable_preprocessing()->set_plane_weak_quantile(bad);
    grasp::v1::ScoreGraspsResponse ignored;
    auto c = Context();
    const grpc::Status s = server_->planner->ScoreGrasps(c.get(), request, &ignored);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_THAT(s.error_message(), HasSubstr(absl::StrCat("preprocessing.plane_weak_quantile must be in [0, 0.5), got ", bad)));
  }
}

// A pen-like rod lying on the client's table: most levelled candidates repeat one another
// (grasp/synthesis/duplicates.h). The answer holds no two duplicates, and the count says how
// many were dropped.
TEST_F(ScoreGraspsTest, DuplicateCandidatesAreDroppedFromTheAnswer) {
  grasp::testutil::SurfaceOptions so;
  so.num_points = 8000;
  so.X_CO = Eigen::Translation3d(0, 0, 0.006) * Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY());
  so.visible_from = Eigen::Vector3d(0.0, -0.4, 0.4);
  so.noise_stddev_m = 0.0005;
  const grasp::PointCloud rod = grasp::testutil::SampleCylinder(0.006, 0.14, /*caps=*/true, so);
  grasp::v1::ScoreGraspsRequest request;
  *request.mutable_cloud() = PackedCloud(rod);
  request.set_seed(5);
  request.set_max_grasps(100);
  request.mutable_scene()->mutable_table()->mutable_normal()->set_z(1.0);
  const grasp::v1::ScoreGraspsResponse r = Score(request);
  ASSERT_GT(r.grasps_size(), 1) << r.empty_reason();
  EXPECT_GT(r.counts().rejected_duplicate(), static_cast<unsigned>(r.grasps_size()));
  const grasp::v1::CandidateCounts& c = r.counts();
  EXPECT_GE(c.synthesized(), c.rejected_cloud_collision() + c.rejected_scene_collision() + c.rejected_too_wide() +
                                 c.rejected_empty() + c.rejected_duplicate() + c.returned());
  const grasp::DuplicateTolerance tolerance;
  for (int i = 0; i < r.grasps_size(); ++i) {
    for (int j = 0; j < i; ++j) {
      EXPECT_FALSE(grasp::AreDuplicates(server::GraspFromProto(r.grasps(i)), server::GraspFromProto(r.grasps(j)),
                                        tolerance))
          << "grasps " << r.grasps(j).id() << " and " << r.grasps(i).id();
    }
  }
}

}  // namespace
}  // namespace graspd::testing
