#include "sim/objects/part_label.h"

#include <array>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include <string>

namespace graspd::sim {
namespace {
constexpr std::array<std::string_view, kNumPartLabels> kPartNames = {
    "body", "handle", "opening", "cap", "blade", "head", "shaft", "tip", "table", "none"};
constexpr std::array<std::string_view, 8> kClassNames = {"mug",    "glass",       "bottle", "knife",
                                                         "hammer", "screwdriver", "pen",    "unknown"};
}  // namespace

std::string_view PartLabelName(PartLabel label) {
  const auto i = static_cast<std::size_t>(label);
  return i < kPartNames.size() ? kPartNames[i] : std::string_view("invalid");
}

std::optional<PartLabel> ParsePartLabel(std::string_view name) {
  for (std::size_t i = 0; i < kPartNames.size(); ++i) {
    if (kPartNames[i] == name) return static_cast<PartLabel>(i);
  }
  return std::nullopt;
}

std::string_view ObjectClassName(ObjectClass object_class) {
  const auto i = static_cast<std::size_t>(object_class);
  return i < kClassNames.size() ? kClassNames[i] : std::string_view("invalid");
}

absl::StatusOr<ObjectClass> ParseObjectClass(std::string_view name) {
  const std::string lower = absl::AsciiStrToLower(std::string(name));
  for (std::size_t i = 0; i < kClassNames.size(); ++i) {
    if (kClassNames[i] == lower) return static_cast<ObjectClass>(i);
  }
  std::string known;
  for (std::string_view n : kClassNames) known += (known.empty() ? "" : ", ") + std::string(n);
  return absl::InvalidArgumentError(
      absl::StrCat("unknown object class '", std::string(name), "'; known: ", known));
}

const std::vector<ObjectClass>& ProceduralObjectClasses() {
  static const std::vector<ObjectClass> kClasses = {ObjectClass::kMug,    ObjectClass::kGlass,
                                                    ObjectClass::kBottle, ObjectClass::kKnife,
                                                    ObjectClass::kHammer, ObjectClass::kScrewdriver,
                                                    ObjectClass::kPen};
  return kClasses;
}

}  // namespace graspd::sim
