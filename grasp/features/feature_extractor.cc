// ComputeFeatures: paper 002 §2.2, the layout of feature_layout.h. Global descriptors (shape
// primitives, elongatedness, opening, convex hull, the projected image) are computed once per
// call; local ones from the points inside each grasp's closing region, with the FPFH and colour
// of each point computed at most once per call (cached across the batch).

#include "grasp/features/feature_extractor.h"

#include <optional>
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "grasp/features/closing_region.h"
#include "grasp/features/colour.h"
#include "grasp/features/feature_layout.h"
#include "grasp/features/fpfh.h"
#include "grasp/features/fpfh_codebook.h"
#include "grasp/features/free_volume.h"
#include "grasp/features/image_gradients.h"
#include "grasp/features/object_cells.h"
#include "grasp/features/openings.h"
#include "grasp/features/shape_primitives.h"
#include "grasp/gripper.h"

namespace grasp {
namespace {

static_assert(layout::kColourChartSize == kNumChartColours, "chart size");
static_assert(layout::kImageHistBins == kImageHistogramBins, "image histogram bins");

struct Layout {
  std::vector<std::string> names;
  std::vector<FeatureGroup> groups;

  void Add(const std::string& group, const std::vector<std::string>& columns, bool is_histogram,
           bool from_rgb = false) {
    groups.push_back(
        {group, static_cast<int>(names.size()), static_cast<int>(columns.size()), is_histogram, from_rgb});
    for (const auto& c : columns) names.push_back(group + "/" + c);
  }
  static std::vector<std::string> Numbered(const std::string& prefix, int n) {
    std::vector<std::string> out;
    for (int i = 0; i < n; ++i) out.push_back(absl::StrCat(prefix, i < 10 ? "0" : "", i));
    return out;
  }
};

const Layout& GetLayout() {
  static const Layout* const kLayout = [] {
    auto* l = new Layout;
    l->Add("shape_primitives", {"sphere", "cylinder", "cuboid"}, false);
    l->Add("elongatedness", {"middle_to_major", "minor_to_major"}, false);
    l->Add("relative_free_volume", {"fraction"}, false);
    l->Add("relative_grasp_position", {"major", "middle", "minor"}, false);
    l->Add("openings", {"present", "angle_rad", "signed_distance"}, false);
    l->Add("fpfh_bow", Layout::Numbered("word_", layout::kFpfhWords), true);
    l->Add("intensity_hist", Layout::Numbered("bin_", layout::kImageHistBins), true, true);
    l->Add("gradient1_hist", Layout::Numbered("bin_", layout::kImageHistBins), true, true);
    l->Add("gradient2_hist", Layout::Numbered("bin_", layout::kImageHistBins), true, true);
    l->Add("gradient3_hist", Layout::Numbered("bin_", layout::kImageHistBins), true, true);
    l->Add("colour_cnh", ColourChartNames(), true, true);
    l->Add("colour_uniformity", {"entropy", "mean", "variance"}, false, true);
    return l;
  }();
  return *kLayout;
}

// Up to `max_points` of `region` evenly spread over its (ascending) order; all when max_points <= 0.
void Subsample(const std::vector<std::uint32_t>& region, int max_points, std::vector<std::uint32_t>* out) {
  out->clear();
  const std::size_t n = region.size();
  if (max_points <= 0 || n <= static_cast<std::size_t>(max_points)) {
    *out = region;
    return;
  }
  for (int k = 0; k < max_points; ++k) out->push_back(region[(static_cast<std::size_t>(k) * n) / max_points]);
}

}  // namespace

const std::vector<std::string>& FeatureNames() { return GetLayout().names; }

void WarmUpFeatureTables() {
  (void)FpfhCodebook::Default();
  (void)ColourChart();
  (void)FeatureNames();
}
const std::vector<FeatureGroup>& FeatureGroups() { return GetLayout().groups; }

const FeatureGroup* FeatureGroupOf(const std::string& name) {
  for (const FeatureGroup& g : FeatureGroups()) {
    if (name.size() > g.name.size() && name.compare(0, g.name.size(), g.name) == 0 && name[g.name.size()] == '/') {
      return &g;
    }
  }
  return nullptr;
}

bool IsHistogramFeature(const std::string& name) {
  const FeatureGroup* g = FeatureGroupOf(name);
  return g != nullptr && g->is_histogram;
}

absl::Status FeatureOptions::Validate() const {
  if (codebook.words.rows() != layout::kFpfhWords || codebook.words.cols() != kFpfhSize) {
    return absl::InvalidArgumentError(absl::StrCat("features.codebook must be ", layout::kFpfhWords, " x ", kFpfhSize,
                                                   ", got ", codebook.words.rows(), " x ", codebook.words.cols()));
  }
  if (!codebook.words.allFinite()) return absl::InvalidArgumentError("features.codebook has non-finite entries");
  if (!std::isfinite(fpfh_radius_m) || fpfh_radius_m <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("features.fpfh_radius_m must be finite and > 0, got ", fpfh_radius_m));
  }
  if (fpfh_max_neighbours < 1 || fpfh_max_neighbours > 256) {
    return absl::InvalidArgumentError(
        absl::StrCat("features.fpfh_max_neighbours must be in [1, 256], got ", fpfh_max_neighbours));
  }
  if (fpfh_max_points_per_grasp < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("features.fpfh_max_points_per_grasp must be >= 0, got ", fpfh_max_points_per_grasp));
  }
  return absl::OkStatus();
}

absl::StatusOr<Eigen::MatrixXd> ComputeFeatures(const PreparedCloud& prepared, const std::vector<Grasp>& grasps,
                                                const GripperSpec& spec, const FeatureOptions& options,
                                                const ObjectCells* given_cells) {
  if (auto s = options.Validate(); !s.ok()) return s;
  if (auto s = ValidateGripperSpec(spec); !s.ok()) return s;
  for (std::size_t g = 0; g < grasps.size(); ++g) {
    if (auto s = ValidateGrasp(grasps[g]); !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("grasps[", g, "]: ", s.message()));
    }
  }
  const PointCloud& cloud = prepared.cloud;
  if (cloud.empty()) return absl::InvalidArgumentError("ComputeFeatures: the prepared cloud is empty");
  if (!prepared.tree) return absl::InvalidArgumentError("ComputeFeatures: the prepared cloud has no kd-tree");

  const int num_grasps = static_cast<int>(grasps.size());
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(num_grasps, layout::kNumFeatures);
  if (num_grasps == 0) return F;
  const ObjectFrame& frame = prepared.frame;

  // ---- Global descriptors, once per call.
  std::optional<ObjectCells> own_cells;
  if (given_cells == nullptr) own_cells = BuildObjectCells(prepared);
  const ObjectCells& cells = given_cells != nullptr ? *given_cells : *own_cells;
  const ShapePrimitiveFit shape = FitShapePrimitives(cells, frame);
  const Eigen::Vector2d elongatedness = Elongatedness(frame);
  const Opening opening = DetectOpening(cells, frame, options.seed);
  const ObjectHull hull = ObjectHull::Build(cells);
  const double largest_extent = frame.extents().cwiseAbs().maxCoeff();
  PointImageValues image;
  const bool has_image = ComputePointImageValues(cloud, prepared.voxel_size_m, &image);

  // ---- Closing regions, then the colour of every point in any of them (one OpenCV call).
  std::vector<std::vector<std::uint32_t>> regions(static_cast<std::size_t>(num_grasps));
  RegionScratch scratch;
  for (int g = 0; g < num_grasps; ++g) PointsInClosingRegion(prepared, grasps[g], spec, &regions[g], &scratch, &cells);
  std::vector<std::int8_t> colour_index;
  if (cloud.has_rgb()) {
    colour_index.assign(cloud.size(), -1);
    std::vector<std::uint32_t> needed;
    std::vector<std::array<std::uint8_t, 3>> rgb;
    for (const auto& region : regions)
      for (std::uint32_t i : region)
        if (colour_index[i] < 0) {
          colour_index[i] = 0;  // mark; assigned below
          needed.push_back(i);
          rgb.push_back(cloud.rgb[i]);
        }
    const std::vector<Eigen::Vector3f> lab = RgbToLab(rgb);
    for (std::size_t k = 0; k < needed.size(); ++k) colour_index[needed[k]] = static_cast<std::int8_t>(QuantizeLab(lab[k]));
  }

  FpfhParams fpfh_params;
  fpfh_params.radius_m = static_cast<float>(options.fpfh_radius_m);
  fpfh_params.max_neighbours = options.fpfh_max_neighbours;
  std::unique_ptr<FpfhCache> fpfh;
  if (cloud.has_normals()) fpfh = std::make_unique<FpfhCache>(cloud.points, cloud.normals, *prepared.tree, fpfh_params);

  const WordIndex words(options.codebook.words);
  std::vector<std::uint32_t> fpfh_points;
  for (int g = 0; g < num_grasps; ++g) {
    const Grasp& grasp = grasps[g];
    const std::vector<std::uint32_t>& region = regions[g];
    auto row = F.row(g);

    // Global: shape primitives, elongatedness.
    row(layout::kShapePrimitives + 0) = shape.sphere_score;
    row(layout::kShapePrimitives + 1) = shape.cylinder_score;
    row(layout::kShapePrimitives + 2) = shape.cuboid_score;
    row(layout::kElongatedness + 0) = elongatedness[0];
    row(layout::kElongatedness + 1) = elongatedness[1];

    row(layout::kFreeVolume) = RelativeFreeVolume(hull, grasp, spec);

    // Relative grasp position: p_O = R_CO^T (p_CG - p_CO), rel_j = (p_O_j - min_j) / extent_j.
    const Eigen::Vector3d p_O = frame.axes.transpose() * (grasp.position - frame.centroid);
    const Eigen::Vector3d extent = frame.extents();
    for (int j = 0; j < 3; ++j) {
      row(layout::kGraspPosition + j) = extent[j] > 1e-9 ? (p_O[j] - frame.extent_min[j]) / extent[j] : 0.5;
    }

    const Eigen::Vector3d op = OpeningFeatures(opening, grasp.position, largest_extent);
    for (int j = 0; j < 3; ++j) row(layout::kOpenings + j) = op[j];

    if (region.empty()) continue;  // every CNH over no points stays 0

    // FPFH bag of words over (a subsample of) the region's points.
    if (fpfh) {
      Subsample(region, options.fpfh_max_points_per_grasp, &fpfh_points);
      const double inc = 1.0 / static_cast<double>(fpfh_points.size());
      for (std::uint32_t i : fpfh_points) {
        row(layout::kFpfhBow + words.Nearest(fpfh->Fpfh(i))) += inc;
      }
    }

    const double inc = 1.0 / static_cast<double>(region.size());
    if (has_image) {
      for (std::uint32_t i : region) {
        row(layout::kIntensityHist + IntensityBin(image.intensity[i])) += inc;
        row(layout::kGradient1Hist + GradientBin(image.gradient[0][i])) += inc;
        row(layout::kGradient2Hist + GradientBin(image.gradient[1][i])) += inc;
        row(layout::kGradient3Hist + GradientBin(image.gradient[2][i])) += inc;
      }
    }
    if (!colour_index.empty()) {
      Eigen::Matrix<double, kNumChartColours, 1> cnh = Eigen::Matrix<double, kNumChartColours, 1>::Zero();
      for (std::uint32_t i : region) cnh[colour_index[i]] += inc;
      row.segment<kNumChartColours>(layout::kColourCnh) = cnh.transpose();
      row.segment<3>(layout::kColourUniformity) = ColourUniformity(cnh).transpose();
    }
  }
  return F;
}

}  // namespace grasp
