#pragma once
// Semantic part labels of procedural (and labelled loaded) meshes, and the object classes the
// papers' demonstrations use (task-constrained-grasping-lmnn-kde §3.1: mugs, glasses, bottles,
// knives, hammers, screwdrivers, pens with caps). Plain enums; names are lower_snake_case.

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace graspd::sim {

/// What a triangle (or a rendered point) belongs to. kTable and kNone never label a mesh
/// triangle: the camera uses them for table points and for pixels that hit nothing.
enum class PartLabel : std::uint8_t {
  kBody = 0,     ///< the main body (mug/glass/bottle wall, pen barrel, anything unlabelled)
  kHandle = 1,   ///< mug handle; knife, hammer and screwdriver grip
  kOpening = 2,  ///< rim and the top band of the inner wall of an open container
  kCap = 3,      ///< bottle cap, pen cap (with its clip)
  kBlade = 4,    ///< knife blade
  kHead = 5,     ///< hammer head
  kShaft = 6,    ///< screwdriver shaft
  kTip = 7,      ///< screwdriver tip
  kTable = 8,    ///< camera only: the support plane z = 0
  kNone = 9,     ///< camera only: the pixel's ray hit nothing
};
inline constexpr int kNumPartLabels = 10;

/// "body", "handle", "opening", "cap", "blade", "head", "shaft", "tip", "table", "none".
std::string_view PartLabelName(PartLabel label);
/// Inverse of PartLabelName (exact, lower case); nullopt for an unknown name.
std::optional<PartLabel> ParsePartLabel(std::string_view name);

enum class ObjectClass : std::uint8_t {
  kMug, kGlass, kBottle, kKnife, kHammer, kScrewdriver, kPen,
  kUnknown,  ///< a loaded mesh without a class
};

/// "mug", "glass", "bottle", "knife", "hammer", "screwdriver", "pen", "unknown".
std::string_view ObjectClassName(ObjectClass object_class);
/// Inverse of ObjectClassName (case-insensitive). INVALID_ARGUMENT naming the input otherwise.
absl::StatusOr<ObjectClass> ParseObjectClass(std::string_view name);
/// The seven classes RandomObject can generate, in enum order.
const std::vector<ObjectClass>& ProceduralObjectClasses();

}  // namespace graspd::sim
