#include "server/server_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace graspd::server {
namespace {

using ::testing::HasSubstr;

TEST(ServerConfigTest, AppliesEveryKeyOnTopOfTheDefaults) {
  ServerOptions o;
  const absl::Status s = ApplyConfigJson(R"({
    "listen": "0.0.0.0:6000", "models_dir": "/models", "gp_max_scored": 20, "worker_threads": 3, "queue_capacity": 9,
    "validation_threads": 5,
    "max_receive_message_bytes": 33554432, "drain_timeout_s": 4.5, "enable_reflection": false,
    "limits": {"max_points": 10, "max_candidates": 20, "max_grasps": 5},
    "defaults": {"num_candidates": 15, "max_grasps": 4, "voxel_size_m": 0.01, "min_collision_free": 7,
                 "max_synthesis_rounds": 2, "plane_weak_quantile": 0.001,
                 "safe_approach_first": false, "safe_approach_within": 7, "safe_approach_unoccluded": false,
                 "safe_approach_clearance_m": 0.008},
    "log": {"format": "json", "level": "debug"},
    "default_gripper": "big",
    "grippers": [{"name": "big", "max_width_m": 0.2}, {"name": "parallel_jaw_85", "finger_length_m": 0.05}]
  })", "test", &o);
  ASSERT_TRUE(s.ok()) << s;
  EXPECT_EQ(o.listen, "0.0.0.0:6000");
  EXPECT_EQ(o.models_dir, "/models");
  EXPECT_EQ(o.gp_max_scored, 20);
  EXPECT_EQ(o.worker_threads, 3);
  EXPECT_EQ(o.validation_threads, 5);
  EXPECT_EQ(o.ResolvedValidationThreads(), 5);
  EXPECT_EQ(o.queue_capacity, 9);
  EXPECT_EQ(o.max_receive_message_bytes, 32 << 20);
  EXPECT_DOUBLE_EQ(o.drain_timeout_s, 4.5);
  EXPECT_FALSE(o.enable_reflection);
  EXPECT_EQ(o.limits.max_points, 10);
  EXPECT_EQ(o.limits.max_candidates, 20);
  EXPECT_EQ(o.limits.max_grasps, 5);
  EXPECT_EQ(o.defaults.num_candidates, 15);
  EXPECT_EQ(o.defaults.max_grasps, 4);
  EXPECT_DOUBLE_EQ(o.defaults.voxel_size_m, 0.01);
  EXPECT_EQ(o.defaults.min_collision_free, 7);
  EXPECT_EQ(o.defaults.max_synthesis_rounds, 2);
  EXPECT_DOUBLE_EQ(o.defaults.plane_weak_quantile, 0.001);
  EXPECT_FALSE(o.defaults.safe_approach_first);
  EXPECT_EQ(o.defaults.safe_approach_within, 7);
  EXPECT_FALSE(o.defaults.safe_approach_unoccluded);
  EXPECT_DOUBLE_EQ(o.defaults.safe_approach_clearance_m, 0.008);
  EXPECT_EQ(o.log_format, "json");
  EXPECT_EQ(o.log_level, "debug");
  ASSERT_EQ(o.grippers.size(), 2u);  // the built-in one was replaced, "big" added
  EXPECT_EQ(o.grippers[0].name, "parallel_jaw_85");
  EXPECT_DOUBLE_EQ(o.grippers[0].finger_length_m, 0.05);
  EXPECT_DOUBLE_EQ(o.grippers[0].max_width_m, grasp::GripperSpec{}.max_width_m);
  EXPECT_EQ(o.grippers[1].name, "big");
  EXPECT_DOUBLE_EQ(o.grippers[1].max_width_m, 0.2);
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
}

TEST(ServerConfigTest, UnknownKeysAndWrongTypesAreErrors) {
  ServerOptions o;
  absl::Status s = ApplyConfigJson(R"({"limits": {"max_point": 1}})", "cfg.json", &o);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("cfg.json: unknown key 'limits.max_point'"));
  s = ApplyConfigJson(R"({"worker_threads": "four"})", "cfg.json", &o);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("cfg.json"));
  s = ApplyConfigJson("{not json", "cfg.json", &o);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ApplyConfigFile("/nonexistent/graspd.json", &o).code(), absl::StatusCode::kNotFound);
}

TEST(ServerOptionsTest, ValidateNamesTheOffendingField) {
  auto message = [](auto mutate) {
    ServerOptions o;
    mutate(&o);
    return std::string(o.Validate().message());
  };
  EXPECT_TRUE(ServerOptions().Validate().ok());
  EXPECT_THAT(message([](ServerOptions* o) { o->listen = "nocolon"; }), HasSubstr("listen must be HOST:PORT"));
  EXPECT_THAT(message([](ServerOptions* o) { o->listen = "127.0.0.1:99999"; }), HasSubstr("'127.0.0.1:99999'"));
  EXPECT_TRUE(message([](ServerOptions* o) { o->listen = "[::]:0"; }).empty());
  EXPECT_THAT(message([](ServerOptions* o) { o->queue_capacity = -1; }), HasSubstr("queue_capacity"));
  EXPECT_THAT(message([](ServerOptions* o) { o->validation_threads = -1; }),
              HasSubstr("validation_threads must be in [0, 1024], got -1"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.plane_weak_quantile = 0.5; }),
              HasSubstr("defaults.plane_weak_quantile must be in [0, 0.5), got 0.5"));
  EXPECT_THAT(message([](ServerOptions* o) { o->gp_max_scored = -2; }), HasSubstr("gp_max_scored must be >= 0, got -2"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.num_candidates = 6000; }),
              HasSubstr("defaults.num_candidates must be in [1, limits.max_candidates=5000], got 6000"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.max_synthesis_rounds = 0; }),
              HasSubstr("max_synthesis_rounds in [1, 64], got 20 and 0"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.min_collision_free = -3; }), HasSubstr("got -3 and 4"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.safe_approach_within = -2; }),
              HasSubstr("defaults.safe_approach_within must be >= 0 (0 = the whole order), got -2"));
  EXPECT_THAT(message([](ServerOptions* o) { o->defaults.safe_approach_clearance_m = 0.05; }),
              HasSubstr("defaults.safe_approach_clearance_m must be in [0, 0.02] m, got 0.05"));
  EXPECT_THAT(message([](ServerOptions* o) { o->default_gripper = "nope"; }), HasSubstr("default_gripper 'nope'"));
  EXPECT_THAT(message([](ServerOptions* o) { o->grippers.push_back(o->grippers[0]); }), HasSubstr("appears twice"));
  EXPECT_THAT(message([](ServerOptions* o) { o->grippers[0].max_width_m = -1; }),
              HasSubstr("gripper 'parallel_jaw_85'"));
  EXPECT_THAT(message([](ServerOptions* o) { o->log_format = "xml"; }), HasSubstr("log_format"));
  EXPECT_THAT(message([](ServerOptions* o) { o->max_receive_message_bytes = 1000; }),
              HasSubstr("max_receive_message_bytes"));
  // The defaults: 128 MiB receive limit, the caps of the API docs.
  const ServerOptions d;
  EXPECT_EQ(d.max_receive_message_bytes, 128 << 20);
  EXPECT_EQ(d.limits.max_points, 2'000'000);
  EXPECT_EQ(d.limits.max_candidates, 5'000);
}

}  // namespace
}  // namespace graspd::server
