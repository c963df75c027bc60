// The geometric request path (DESIGN.md steps 2-5): preprocess once, synthesize (paper 002
// §2.3), collide (FCL), order by the task-agnostic geometric score, describe the kept grasps with
// the features of paper 002 §2.2 and the metrics of paper 003 Table 4.1.
//
// Geometric score (task-agnostic ranking, higher is better, in [0, 1]). From the prepared points
// P inside the closing region of a grasp with closing b, axis y, approach a and centre p:
//
//   antipodal = mean_{i in P} |n_i . b|                 surfaces facing the pads (1 = flat faces
//                                                       parallel to the pads: no slip torque)
//   centred   = 1 - min(1, |mean_i (q_i - p).y| / (finger_width / 2))
//                                                       object centred across the pad width
//   depth     = min(1, (max_i (q_i - p).a - min_i (q_i - p).a) / finger_length)
//                                                       how much of the finger length is used
//   score     = 0.6 antipodal + 0.2 centred + 0.2 depth
//
// Table retreat (PlanGrasps only): a candidate whose palm or fingers dip into the scene's table
// plane is moved back along -approach until every box corner is 2 mm above the plane, when its
// approach points into the table (a.n <= -0.2) and the retreat is at most one finger length; the
// moved grasp is checked again like any other. Synthesis places the closing region on the object
// without knowing the table, so without this step a flat object on a table (a knife, a pen)
// would get almost no collision-free top grasps. EvaluateGrasps checks grasps as given.
//
// Deepening (PlanGrasps only, with CollisionOptions::require_grip): a candidate whose pads meet
// the object less than 12 mm past their fingertip edges (the grip rule rejects it below 6 mm,
// grip_check.h) is moved along +approach in 4 mm steps, at most finger_length / 2, its width
// opened where needed to 2 max |x| + width_margin of the points now between the pads (the section
// further in is often wider: a chord of a cylinder grows toward the diameter). The deepest move
// that passes every check replaces it, the search stopping at 12 mm or at the first move that
// collides (further in only collides more); a rejected candidate with no passing move is dropped,
// a kept one stays as it was. The random height of paper 002 §2.3 is kept as the start; this is
// our addition. Why: the contacts of 63 of the 92 collision-free candidates on held-out mug cloud
// o0_v0 (500 candidates, no scene table) lay less than 6 mm past the fingertips, and rejecting
// them all left table_mug.pcd with 4 of 32 grasps (14 with deepening; o0_v0: 29 -> 57 of 92);
// and in the reduced held-out evaluation (bench/README "Evaluation") top-5 grasps whose contacts
// lay 4-8 mm past the fingertips held 75 % of their shake trials, 8-12 mm 83 %, 12-20 mm 95 %.
// Deepening the kept ones below 12 mm too (it was: only the rejected ones, to 10 mm) raised the
// top-1 success of random collision-free candidates from 72.1 to 74.5 % and of the default
// task-aware order from 69.4 to 73.0 % (same held-out clouds, zoo regenerated).
//
// Without normals `antipodal` is 0.5 (neutral). Ties are broken by the candidate id, so the order
// is a pure function of (cloud, options, seed).

#include "grasp/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "absl/strings/str_cat.h"
#include "grasp/collision/grip_check.h"
#include "grasp/features/closing_region.h"
#include "grasp/features/object_cells.h"
#include "grasp/gripper.h"
#include "grasp/parallel_for.h"

namespace grasp {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

absl::Status Stop(const StopCheck& stop) { return stop ? stop() : absl::OkStatus(); }

double GeometricScore(const PreparedCloud& cloud, const ObjectCells& cells, const Grasp& grasp,
                      const GripperSpec& spec, std::vector<std::uint32_t>* inside, RegionScratch* scratch) {
  PointsInClosingRegion(cloud, grasp, spec, inside, scratch, &cells);
  if (inside->empty()) return 0.0;
  const Eigen::Vector3d b = grasp.closing(), y = grasp.axis(), a = grasp.approach();
  const bool normals = cloud.cloud.has_normals();
  double antipodal = 0.0, mean_y = 0.0;
  double a_min = std::numeric_limits<double>::infinity(), a_max = -a_min;
  for (std::uint32_t i : *inside) {
    const Eigen::Vector3d d = cloud.cloud.points[i].cast<double>() - grasp.position;
    if (normals) antipodal += std::abs(cloud.cloud.normals[i].cast<double>().dot(b));
    mean_y += d.dot(y);
    a_min = std::min(a_min, d.dot(a));
    a_max = std::max(a_max, d.dot(a));
  }
  const double n = static_cast<double>(inside->size());
  antipodal = normals ? antipodal / n : 0.5;
  mean_y /= n;
  const double centred = 1.0 - std::min(1.0, std::abs(mean_y) / (0.5 * spec.finger_width_m));
  const double depth = std::min(1.0, (a_max - a_min) / spec.finger_length_m);
  return 0.6 * antipodal + 0.2 * centred + 0.2 * depth;
}

constexpr double kTableClearance = 0.002;

std::optional<Grasp> RetreatFromTable(const Grasp& grasp, const GripperSpec& spec, const Plane& table,
                                      const CollisionOptions& collision) {
  const double a_n = grasp.approach().dot(table.normal);
  if (a_n > -0.2) return std::nullopt;  // backing off would barely raise the gripper
  // The boxes the collision check will test (swept along the approach when it checks that).
  const GripperBoxes boxes = collision.check_approach
                                 ? MakeSweptGripperBoxes(grasp, spec, collision.open_clearance_m)
                                 : MakeGripperBoxes(grasp, spec);
  const double lowest = LowestCornerDistance(boxes, table);
  if (lowest >= kTableClearance) return std::nullopt;
  // Moving by -s a raises every point by s (-a.n).
  const double s = (kTableClearance - lowest) / -a_n;
  if (s > spec.finger_length_m) return std::nullopt;
  Grasp moved = grasp;
  moved.position -= s * grasp.approach();
  return moved;
}

constexpr double kDeepenStep = 0.004;

constexpr double kDeepenTargetDepth = 0.012;

// The width a grasp at `grasp`'s pose needs: 2 max_i |x_i| + margin over the points between the
// pads opened to max_width (x_i = (q_i - p).closing), at least grasp.width_m; 0 if more than
// max_width (the object is too wide there).
double WidthNeeded(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec, double margin,
                   std::vector<std::uint32_t>* inside, RegionScratch* scratch) {
  Grasp open = grasp;
  open.width_m = spec.max_width_m;
  PointsInClosingRegion(cloud, open, spec, inside, scratch);
  double reach = 0.0;
  for (std::uint32_t i : *inside) {
    reach = std::max(reach, std::abs((cloud.cloud.points[i].cast<double>() - grasp.position).dot(grasp.closing())));
  }
  const double width = std::max(grasp.width_m, 2.0 * reach + margin);
  return width <= spec.max_width_m ? width : 0.0;
}

// The deepest pose along +approach (4 mm steps, at most L/2) that passes every check, stopping at
// kDeepenTargetDepth or at the first move that collides; only a pose deeper than `start_depth_m`
// (the grasp's own contact depth if it passes, else < 0) counts.
std::optional<Grasp> Deepen(const PreparedCloud& cloud, const Grasp& grasp, const GripperSpec& spec,
                            const CollisionChecker& checker, double width_margin, double start_depth_m) {
  std::optional<Grasp> found;
  double best_depth = start_depth_m;
  bool passed = start_depth_m >= 0.0;
  std::vector<std::uint32_t> inside;
  RegionScratch scratch;
  for (double s = kDeepenStep; s <= 0.5 * spec.finger_length_m + 1e-9; s += kDeepenStep) {
    Grasp moved = grasp;
    moved.position += s * grasp.approach();
    // Further in, the object may be wider than the synthesized width: open the pads to it.
    moved.width_m = WidthNeeded(cloud, moved, spec, width_margin, &inside, &scratch);
    if (moved.width_m <= 0.0) break;
    GripContacts grip;
    const RejectReason r = checker.Check(moved, &grip);
    if (r == RejectReason::kOk) {
      passed = true;
      if (grip.contact_depth_m > best_depth) {
        found = moved;
        best_depth = grip.contact_depth_m;
      }
      if (best_depth >= kDeepenTargetDepth) break;
    } else if (passed || r != RejectReason::kEmptyClosingRegion) {
      break;
    }
  }
  return found;
}

// Geometric scores and collision verdicts of `grasps`, split over `threads` (same output).
// With `adjust` (PlanGrasps), candidates that meet the `table` (if any) are retreated
// (RetreatFromTable) and those the grip rule rejects are deepened (Deepen), in place.
void CheckAndScore(const PreparedCloud& cloud, const CollisionChecker& checker, const ObjectCells& cells,
                   const GripperSpec& spec, std::vector<Grasp>* grasps_in_out, const Plane* table, bool adjust,
                   double width_margin, int threads, std::vector<RejectReason>* reasons, std::vector<double>* scores,
                   bool score_rejected) {
  std::vector<Grasp>& grasps = *grasps_in_out;
  reasons->assign(grasps.size(), RejectReason::kOk);
  scores->assign(grasps.size(), 0.0);
  ParallelFor(
      grasps.size(), threads,
      [&](std::size_t begin, std::size_t end, int) {
        std::vector<std::uint32_t> inside;
        RegionScratch scratch;
        for (std::size_t i = begin; i < end; ++i) {
          GripContacts grip;
          (*reasons)[i] = checker.Check(grasps[i], &grip);
          if (adjust && (*reasons)[i] == RejectReason::kCollidesWithScene && table != nullptr) {
            if (std::optional<Grasp> moved = RetreatFromTable(grasps[i], spec, *table, checker.options())) {
              const RejectReason again = checker.Check(*moved, &grip);
              if (again == RejectReason::kOk) {
                grasps[i] = *moved;
                (*reasons)[i] = again;
              }
            }
          }
          // Deepen what the grip rule rejects, and what it keeps with contacts short of the target.
          const bool rejected_grip = (*reasons)[i] == RejectReason::kEmptyClosingRegion;
          const bool shallow = (*reasons)[i] == RejectReason::kOk && grip.contact_depth_m < kDeepenTargetDepth;
          if (adjust && checker.options().require_grip && (rejected_grip || shallow)) {
            if (std::optional<Grasp> moved = Deepen(cloud, grasps[i], spec, checker, width_margin,
                                                    shallow ? grip.contact_depth_m : -1.0)) {
              grasps[i] = *moved;
              (*reasons)[i] = RejectReason::kOk;
            }
          }
          if ((*reasons)[i] == RejectReason::kOk || score_rejected) {
            (*scores)[i] = GeometricScore(cloud, cells, grasps[i], spec, &inside, &scratch);
          }
        }
      },
      /*min_per_thread=*/32);
}

absl::Status Describe(const PreparedCloud& cloud, const ObjectCells& cells, const std::vector<Grasp>& grasps,
                      const GripperSpec& spec, const PlanOptions& options, const StopCheck& stop,
                      Eigen::MatrixXd* features,
                      Eigen::MatrixXd* metrics, StageTimings* timings) {
  if (options.compute_features && !grasps.empty()) {
    const Clock::time_point t = Clock::now();
    absl::StatusOr<Eigen::MatrixXd> f = ComputeFeatures(cloud, grasps, spec, options.features, &cells);
    if (!f.ok()) return f.status();
    *features = *std::move(f);
    timings->features_ms = MsSince(t);
    if (absl::Status s = Stop(stop); !s.ok()) return s;
  }
  if (options.compute_metrics && !grasps.empty()) {
    const Clock::time_point t = Clock::now();
    if (options.compute_features && options.metric_rows) {
      absl::StatusOr<std::vector<int>> rows = options.metric_rows(*features);
      if (!rows.ok()) return rows.status();
      std::vector<Grasp> subset;
      subset.reserve(rows->size());
      for (std::size_t k = 0; k < rows->size(); ++k) {
        const int r = (*rows)[k];
        if (r < 0 || r >= static_cast<int>(grasps.size()) || (k > 0 && r <= (*rows)[k - 1])) {
          return absl::InternalError(absl::StrCat("metric row selector returned row ", r, " at position ", k,
                                                  " (need ascending rows in [0, ", grasps.size(), "))"));
        }
        subset.push_back(grasps[static_cast<std::size_t>(r)]);
      }
      *metrics = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(grasps.size()),
                                           static_cast<Eigen::Index>(QualityMetricNames().size()),
                                           std::numeric_limits<double>::quiet_NaN());
      if (!subset.empty()) {
        absl::StatusOr<Eigen::MatrixXd> m = ComputeQualityMetrics(cloud, subset, spec, options.metrics, &cells);
        if (!m.ok()) return m.status();
        for (std::size_t k = 0; k < rows->size(); ++k) metrics->row((*rows)[k]) = m->row(static_cast<Eigen::Index>(k));
      }
    } else {
      absl::StatusOr<Eigen::MatrixXd> m = ComputeQualityMetrics(cloud, grasps, spec, options.metrics, &cells);
      if (!m.ok()) return m.status();
      *metrics = *std::move(m);
    }
    timings->metrics_ms = MsSince(t);
  }
  return absl::OkStatus();
}

// The scene the checks use: the caller's, or with PlanOptions::table_from_removed_plane and no
// table of its own, with the plane preprocessing removed as its table.
Scene SceneWithTable(const Scene& scene, const PreparedCloud& pc, const PlanOptions& options) {
  Scene out = scene;
  if (options.table_from_removed_plane && !out.table && pc.stats.table_plane) out.table = pc.stats.table_plane;
  return out;
}

// The collision-free candidates, best geometric score first (ties by id), without the
// duplicates of better-ranked ones (PlanOptions::duplicates).
std::vector<std::size_t> RankedDistinct(const std::vector<Grasp>& candidates, const std::vector<RejectReason>& reasons,
                                        const std::vector<double>& scores, const DuplicateTolerance& tolerance,
                                        std::size_t* collision_free) {
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (reasons[i] == RejectReason::kOk) kept.push_back(i);
  }
  std::stable_sort(kept.begin(), kept.end(), [&](std::size_t a, std::size_t b) {
    if (scores[a] != scores[b]) return scores[a] > scores[b];
    return candidates[a].id < candidates[b].id;
  });
  *collision_free = kept.size();
  return KeepDistinct(candidates, kept, tolerance);
}

/// How safe each of n grasps' approach is (CollisionChecker::OccludedFraction and
/// ApproachClearance capped at kApproachClearanceCapM), handed to set(k, occluded, clearance).
template <typename GraspAt, typename Set>
void MeasureApproaches(const CollisionChecker& checker, std::size_t n, const GraspAt& grasp_at, int num_threads,
                       const Set& set) {
  ParallelFor(
      n, num_threads,
      [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t k = begin; k < end; ++k) {
          const Grasp& g = grasp_at(k);
          set(k, checker.OccludedFraction(g), checker.ApproachClearance(g, kApproachClearanceCapM));
        }
      },
      /*min_per_thread=*/32);
}

}  // namespace

absl::StatusOr<PlanResult> PlanGrasps(const PointCloud& cloud, const Scene& scene, const GripperSpec& spec,
                                      const PlanOptions& options, const StopCheck& stop) {
  if (absl::Status s = ValidateGripperSpec(spec); !s.ok()) return s;
  if (options.max_grasps < 0) {
    return absl::InvalidArgumentError(absl::StrCat("max_grasps must be >= 0, got ", options.max_grasps));
  }
  const Clock::time_point start = Clock::now();
  PlanResult result;

  Clock::time_point t = Clock::now();
  absl::StatusOr<std::unique_ptr<PreparedCloud>> prepared = Preprocess(cloud, options.preprocess);
  if (!prepared.ok()) return prepared.status();
  result.prepared = std::move(*prepared);
  const PreparedCloud& pc = *result.prepared;
  result.preprocess = pc.stats;
  result.object_frame = pc.frame;
  result.timings.preprocess_ms = MsSince(t);
  if (absl::Status s = Stop(stop); !s.ok()) return s;

  const Scene scene_used = SceneWithTable(scene, pc, options);
  t = Clock::now();
  const CollisionChecker checker(pc, scene_used, spec, options.collision);
  const ObjectCells cells = BuildObjectCells(pc);
  result.timings.collision_ms = MsSince(t);
  std::vector<Grasp> candidates;
  std::vector<RejectReason> reasons;
  std::vector<double> scores;
  std::size_t collision_free = 0;
  std::vector<std::size_t> kept;  // the distinct collision-free candidates so far, best first
  SynthesisOptions round = options.synthesis;
  if (options.level_to_table && !round.support_plane && scene_used.table) round.support_plane = *scene_used.table;
  const int max_rounds = std::max(1, options.max_synthesis_rounds);
  while (result.synthesis_rounds < max_rounds &&
         (result.synthesis_rounds == 0 || kept.size() < static_cast<std::size_t>(std::max(0, options.min_collision_free)))) {
    round.first_index = static_cast<std::uint32_t>(result.synthesis_rounds) *
                        static_cast<std::uint32_t>(std::max(0, options.synthesis.num_candidates));
    ++result.synthesis_rounds;
    t = Clock::now();
    SynthesisStats synthesis_stats;
    std::vector<Grasp> batch = SynthesizeGrasps(pc, spec, round, &synthesis_stats);
    result.candidates_synthesized += batch.size() + synthesis_stats.too_wide;
    result.rejected_too_wide += synthesis_stats.too_wide;
    result.candidates_levelled += synthesis_stats.levelled;
    result.timings.synthesis_ms += MsSince(t);
    if (absl::Status s = Stop(stop); !s.ok()) return s;

    t = Clock::now();
    std::vector<RejectReason> batch_reasons;
    std::vector<double> batch_scores;
    CheckAndScore(pc, checker, cells, spec, &batch, scene_used.table ? &*scene_used.table : nullptr, /*adjust=*/true,
                  options.synthesis.width_margin_m, options.synthesis.num_threads, &batch_reasons, &batch_scores,
                  /*score_rejected=*/false);
    candidates.insert(candidates.end(), batch.begin(), batch.end());
    reasons.insert(reasons.end(), batch_reasons.begin(), batch_reasons.end());
    scores.insert(scores.end(), batch_scores.begin(), batch_scores.end());
    kept = RankedDistinct(candidates, reasons, scores, options.duplicates, &collision_free);
    result.timings.collision_ms += MsSince(t);
    if (absl::Status s = Stop(stop); !s.ok()) return s;
  }
  t = Clock::now();
  for (const RejectReason reason : reasons) {
    switch (reason) {
      case RejectReason::kOk: break;
      case RejectReason::kCollidesWithCloud: ++result.rejected_cloud_collision; break;
      case RejectReason::kCollidesWithScene: ++result.rejected_scene_collision; break;
      case RejectReason::kTooWide: ++result.rejected_too_wide; break;
      case RejectReason::kEmptyClosingRegion: ++result.rejected_empty; break;
    }
  }
  result.rejected_duplicate = collision_free - kept.size();
  if (options.max_grasps > 0 && kept.size() > static_cast<std::size_t>(options.max_grasps)) {
    kept.resize(options.max_grasps);
  }
  result.timings.collision_ms += MsSince(t);
  if (absl::Status s = Stop(stop); !s.ok()) return s;

  std::vector<Grasp> described;
  described.reserve(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) {
    PlannedGrasp planned;
    planned.grasp = candidates[kept[k]];
    planned.geometric_score = scores[kept[k]];
    planned.row = static_cast<int>(k);
    described.push_back(planned.grasp);
    result.grasps.push_back(std::move(planned));
  }
  // How safe each kept grasp's approach is: the occluded share of its swept volume and the room
  // its opened hand leaves (for orders that prefer safe approaches: server
  // RequestDefaults::safe_approach_first).
  t = Clock::now();
  MeasureApproaches(
      checker, result.grasps.size(), [&](std::size_t k) -> const Grasp& { return result.grasps[k].grasp; },
      options.synthesis.num_threads, [&](std::size_t k, double occluded, double clearance) {
        result.grasps[k].occluded_fraction = occluded;
        result.grasps[k].approach_clearance_m = clearance;
      });
  result.timings.collision_ms += MsSince(t);
  if (absl::Status s = Describe(pc, cells, described, spec, options, stop, &result.features, &result.metrics,
                                &result.timings);
      !s.ok()) {
    return s;
  }
  result.timings.total_ms = MsSince(start);
  return result;
}

absl::StatusOr<EvaluateResult> EvaluateGrasps(const PointCloud& cloud, const Scene& scene, const GripperSpec& spec,
                                              const std::vector<Grasp>& grasps, const PlanOptions& options,
                                              const StopCheck& stop) {
  if (absl::Status s = ValidateGripperSpec(spec); !s.ok()) return s;
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    if (absl::Status s = ValidateGrasp(grasps[i]); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("grasps[", i, "]: ", s.message()));
    }
  }
  const Clock::time_point start = Clock::now();
  EvaluateResult result;
  Clock::time_point t = Clock::now();
  absl::StatusOr<std::unique_ptr<PreparedCloud>> prepared = Preprocess(cloud, options.preprocess);
  if (!prepared.ok()) return prepared.status();
  const PreparedCloud& pc = **prepared;
  result.preprocess = pc.stats;
  result.timings.preprocess_ms = MsSince(t);
  if (absl::Status s = Stop(stop); !s.ok()) return s;

  t = Clock::now();
  const CollisionChecker checker(pc, SceneWithTable(scene, pc, options), spec, options.collision);
  const ObjectCells cells = BuildObjectCells(pc);
  std::vector<Grasp> as_given = grasps;
  CheckAndScore(pc, checker, cells, spec, &as_given, /*table=*/nullptr, /*adjust=*/false, 0.0,
                options.synthesis.num_threads, &result.reasons, &result.geometric_scores, /*score_rejected=*/true);
  result.occluded_fractions.resize(grasps.size());
  result.approach_clearances_m.resize(grasps.size());
  MeasureApproaches(
      checker, grasps.size(), [&](std::size_t k) -> const Grasp& { return grasps[k]; }, options.synthesis.num_threads,
      [&](std::size_t k, double occluded, double clearance) {
        result.occluded_fractions[k] = occluded;
        result.approach_clearances_m[k] = clearance;
      });
  result.timings.collision_ms = MsSince(t);
  if (absl::Status s = Stop(stop); !s.ok()) return s;

  if (absl::Status s = Describe(pc, cells, grasps, spec, options, stop, &result.features, &result.metrics, &result.timings);
      !s.ok()) {
    return s;
  }
  result.timings.total_ms = MsSince(start);
  return result;
}

}  // namespace grasp
