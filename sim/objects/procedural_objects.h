#pragma once
// Procedural, labelled objects of the classes the papers demonstrate on (DESIGN.md "Training
// data"; task-constrained-grasping-lmnn-kde §3.1). Each class has a parameter struct (every field
// documented with the range RandomObject draws it from, uniformly), a Make function and a seeded
// draw. Frame O: metres, z up, resting on z = 0 (see labelled_mesh.h).
//
// | class       | pose in O                         | parts (PartLabel)                          |
// |-------------|-----------------------------------|--------------------------------------------|
// | mug         | upright, axis = z, handle at +x   | body, handle, opening (rim + top band)     |
// | glass       | upright, axis = z                 | body, opening (rim + top band)             |
// | bottle      | upright, axis = z (solid, capped) | body (incl. shoulder and neck), cap        |
// | knife       | lying flat, blade toward +x       | handle (x < 0), blade (x > 0)              |
// | hammer      | lying on its side, head at +x     | handle, head (long side along y)           |
// | screwdriver | lying, tip toward +x              | handle, shaft, tip                         |
// | pen         | lying, cap toward +x              | body, cap (with clip at +y)                |
// Open containers carry their opening disc in LabelledMesh::openings. Colours: each part gets an
// sRGB colour drawn from a small per-class palette (metal parts grey), jittered by +-12 per channel.
//
// Determinism: RandomObject(c, seed) is a pure function of (c, seed) (std::mt19937_64).

#include <cstdint>

#include "absl/status/statusor.h"
#include "sim/objects/labelled_mesh.h"

namespace graspd::sim {

struct MugParams {
  double radius_bottom_m = 0.04;     ///< outer radius at z = 0: [0.030, 0.045]
  double radius_top_m = 0.042;       ///< outer radius at the rim: radius_bottom x [1.0, 1.12]
  double height_m = 0.10;            ///< [0.080, 0.120]
  double wall_m = 0.004;             ///< [0.003, 0.006]
  double bottom_m = 0.006;           ///< bottom thickness: [0.004, 0.008]
  double opening_band_m = 0.01;      ///< inner-wall band below the rim labelled kOpening (fixed)
  double handle_low = 0.25;          ///< lower handle joint at handle_low x height: [0.18, 0.30]
  double handle_high = 0.78;         ///< upper joint at handle_high x height: [0.68, 0.80]
  double handle_reach_m = 0.028;     ///< how far the handle's centre line leaves the wall: [0.020, 0.035]
  double handle_radius_m = 0.0055;   ///< handle tube radius: [0.004, 0.007]
  int segments = 32;                 ///< around the axis (fixed)
};

struct GlassParams {
  double radius_bottom_m = 0.03;  ///< [0.025, 0.035]
  double radius_top_m = 0.035;    ///< radius_bottom x [1.0, 1.3]
  double height_m = 0.11;         ///< [0.080, 0.150]
  double wall_m = 0.003;          ///< [0.002, 0.004]
  double base_m = 0.01;           ///< solid base: [0.005, 0.015]
  double opening_band_m = 0.01;   ///< (fixed)
  int segments = 32;
};

struct BottleParams {
  double body_radius_m = 0.035;      ///< [0.025, 0.045]
  double body_height_m = 0.15;       ///< straight part: [0.10, 0.20]
  double shoulder_height_m = 0.035;  ///< [0.020, 0.050]
  double neck_radius_m = 0.013;      ///< [0.010, 0.016]
  double neck_height_m = 0.025;      ///< [0.015, 0.040]
  double cap_radius_m = 0.015;       ///< neck_radius + [0.001, 0.003]
  double cap_height_m = 0.018;       ///< [0.012, 0.025]
  int segments = 32;
};

struct KnifeParams {
  double blade_length_m = 0.14;       ///< [0.08, 0.20]
  double blade_width_m = 0.025;       ///< [0.015, 0.040]
  double blade_thickness_m = 0.002;   ///< [0.0015, 0.003]
  double handle_length_m = 0.10;      ///< [0.08, 0.12]
  double handle_width_m = 0.02;       ///< [0.015, 0.025]
  double handle_thickness_m = 0.014;  ///< [0.010, 0.018]
};

struct HammerParams {
  double handle_length_m = 0.28;   ///< butt to head centre: [0.22, 0.33]
  double handle_width_m = 0.024;   ///< along y: [0.018, 0.030]
  double handle_height_m = 0.016;  ///< along z: [0.012, 0.020]
  double head_length_m = 0.10;     ///< along y: [0.08, 0.13]
  double head_width_m = 0.028;     ///< along x: [0.020, 0.035]
  double head_height_m = 0.028;    ///< along z: [0.022, 0.035]
};

struct ScrewdriverParams {
  double handle_radius_m = 0.014;  ///< [0.011, 0.018]
  double handle_length_m = 0.10;   ///< [0.08, 0.12]
  double shaft_radius_m = 0.003;   ///< [0.002, 0.004]
  double shaft_length_m = 0.10;    ///< [0.06, 0.15], excluding the tip
  double tip_length_m = 0.01;      ///< [0.008, 0.012]
  int segments = 24;
};

struct PenParams {
  double radius_m = 0.005;      ///< barrel radius: [0.004, 0.006]
  double length_m = 0.14;       ///< barrel, back end to the tip cone's end: [0.12, 0.15]
  double cap_length_m = 0.04;   ///< [0.030, 0.050]
  double cap_extra_m = 0.0008;  ///< cap radius = radius + [0.0005, 0.0012]
  double clip_length_m = 0.03;  ///< cap_length x [0.6, 0.8]
  int segments = 20;
};

/// Builders (deterministic, no randomness). Colours are left at the given defaults
/// (`part_rgb`), density at the class default. @pre parameters inside or near their ranges.
LabelledMesh MakeMug(const MugParams& p);
LabelledMesh MakeGlass(const GlassParams& p);
LabelledMesh MakeBottle(const BottleParams& p);
LabelledMesh MakeKnife(const KnifeParams& p);
LabelledMesh MakeHammer(const HammerParams& p);
LabelledMesh MakeScrewdriver(const ScrewdriverParams& p);
LabelledMesh MakePen(const PenParams& p);

/// Class-typical uniform densities [kg/m^3] used by the builders: mug 2000 (ceramic), glass 2500,
/// bottle 1000 (full), knife 4000, hammer 3000, screwdriver 1500, pen 1200 (single-density
/// approximations of steel + plastic/wood parts).
double DefaultDensity(ObjectClass object_class);

/// Draws the class's parameters (ranges above) and colours from `seed`, builds the mesh, and
/// records class and seed. INVALID_ARGUMENT for kUnknown.
absl::StatusOr<LabelledMesh> RandomObject(ObjectClass object_class, std::uint64_t seed);

}  // namespace graspd::sim
