// Procedural labelled objects, mesh IO and the SimObject conversion (sim/objects/).
#include <algorithm>
#include <cmath>
#include <map>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"

#include "sim/camera/ray_caster.h"
#include "sim/objects/labelled_mesh.h"
#include "sim/objects/mesh_io.h"
#include "sim/objects/procedural_objects.h"
#include "sim/prepared_object.h"

namespace graspd::sim {
namespace {

/// Connected components of triangles sharing a vertex (union-find).
std::vector<int> ComponentOfTriangle(const TriangleMesh& m, int* num_components) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : m.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::vector<int> id(m.vertices.size(), -1), comp;
  int n = 0;
  for (const auto& t : m.triangles) {
    const int r = find(t[0]);
    if (id[r] < 0) id[r] = n++;
    comp.push_back(id[r]);
  }
  *num_components = n;
  return comp;
}

std::set<PartLabel> PartsOf(const LabelledMesh& m) { return {m.labels.begin(), m.labels.end()}; }

std::string TempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

TEST(ProceduralObjectsTest, EveryClassIsValidClosedOutwardAndRestsOnTheTable) {
  for (ObjectClass c : ProceduralObjectClasses()) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE(std::string(ObjectClassName(c)) + " seed " + std::to_string(seed));
      auto m = RandomObject(c, seed);
      ASSERT_TRUE(m.ok()) << m.status();
      ASSERT_TRUE(ValidateLabelledMesh(*m).ok());
      EXPECT_EQ(m->object_class, c);
      EXPECT_EQ(m->seed, seed);
      EXPECT_EQ(CountOpenOrInconsistentEdges(m->mesh), 0u);
      const Eigen::AlignedBox3d box = MeshBounds(m->mesh);
      EXPECT_NEAR(box.min().z(), 0.0, 1e-12);
      EXPECT_GT(box.sizes().maxCoeff(), 0.05);
      EXPECT_LT(box.sizes().maxCoeff(), 0.5);
      // Every component (closed by the edge check) encloses a positive volume: outward normals.
      int nc = 0;
      const std::vector<int> comp = ComponentOfTriangle(m->mesh, &nc);
      std::vector<double> volume6(nc, 0.0);
      for (std::size_t i = 0; i < m->mesh.triangles.size(); ++i) {
        const auto& t = m->mesh.triangles[i];
        const auto& v = m->mesh.vertices;
        volume6[comp[i]] += v[t[0]].dot(v[t[1]].cross(v[t[2]]));
      }
      for (int k = 0; k < nc; ++k) EXPECT_GT(volume6[k], 0.0) << "component " << k;
      EXPECT_GT(LabelledMeshMass(*m).mass_kg, 0.005);
    }
  }
}

TEST(ProceduralObjectsTest, ClassesHaveTheirParts) {
  using P = PartLabel;
  const std::vector<std::pair<ObjectClass, std::set<P>>> expected = {
      {ObjectClass::kMug, {P::kBody, P::kHandle, P::kOpening}},
      {ObjectClass::kGlass, {P::kBody, P::kOpening}},
      {ObjectClass::kBottle, {P::kBody, P::kCap}},
      {ObjectClass::kKnife, {P::kBlade, P::kHandle}},
      {ObjectClass::kHammer, {P::kHead, P::kHandle}},
      {ObjectClass::kScrewdriver, {P::kHandle, P::kShaft, P::kTip}},
      {ObjectClass::kPen, {P::kBody, P::kCap}}};
  for (const auto& [c, parts] : expected) {
    auto m = RandomObject(c, 7);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(PartsOf(*m), parts) << ObjectClassName(c);
    EXPECT_EQ(m->openings.empty(), !(c == ObjectClass::kMug || c == ObjectClass::kGlass)) << ObjectClassName(c);
  }
}

TEST(ProceduralObjectsTest, SameSeedSameObjectOtherSeedOtherObject) {
  for (ObjectClass c : ProceduralObjectClasses()) {
    auto a = RandomObject(c, 42), b = RandomObject(c, 42), d = RandomObject(c, 43);
    ASSERT_TRUE(a.ok() && b.ok() && d.ok());
    ASSERT_EQ(a->mesh.vertices.size(), b->mesh.vertices.size());
    for (std::size_t i = 0; i < a->mesh.vertices.size(); ++i) ASSERT_EQ(a->mesh.vertices[i], b->mesh.vertices[i]);
    EXPECT_EQ(a->part_rgb, b->part_rgb);
    EXPECT_NE(MeshBounds(a->mesh).sizes(), MeshBounds(d->mesh).sizes()) << ObjectClassName(c);
  }
  EXPECT_FALSE(RandomObject(ObjectClass::kUnknown, 1).ok());
}

TEST(ProceduralObjectsTest, DrawnSizesStayInTheDocumentedRanges) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Eigen::Vector3d mug = MeshBounds(RandomObject(ObjectClass::kMug, seed)->mesh).sizes();
    EXPECT_GE(mug.z(), 0.080 - 1e-9);
    EXPECT_LE(mug.z(), 0.120 + 1e-9);
    // Depth along y = 2 r_top at most 2 * 0.045 * 1.12; the handle adds reach along +x.
    EXPECT_LE(mug.y(), 2 * 0.045 * 1.12 + 1e-9);
    EXPECT_GT(mug.x(), mug.y());
    const Eigen::Vector3d knife = MeshBounds(RandomObject(ObjectClass::kKnife, seed)->mesh).sizes();
    EXPECT_GE(knife.x(), 0.08 + 0.08 - 1e-9);
    EXPECT_LE(knife.x(), 0.20 + 0.12 + 1e-9);
    EXPECT_LE(knife.z(), 0.018 + 1e-9);  // lying flat: the handle is the thickest part
  }
}

TEST(ProceduralObjectsTest, GlassVolumeMatchesThePolygonalShellInClosedForm) {
  GlassParams p;
  p.radius_bottom_m = p.radius_top_m = 0.03;
  p.height_m = 0.1;
  p.wall_m = 0.003;
  p.base_m = 0.01;
  p.segments = 32;
  const LabelledMesh m = MakeGlass(p);
  // A regular S-gon of circumradius r has area (S / 2) r^2 sin(2 pi / S):
  // V = A(R) H - A(R - t) (H - base).
  const double S = p.segments, f = 0.5 * S * std::sin(2.0 * M_PI / S);
  const double R = p.radius_bottom_m, t = p.wall_m, H = p.height_m;
  const double expected = f * (R * R * H - (R - t) * (R - t) * (H - p.base_m));
  EXPECT_NEAR(LabelledMeshMass(m).volume_m3, expected, 1e-12);
  ASSERT_EQ(m.openings.size(), 1u);
  EXPECT_NEAR(m.openings[0].center.z(), H, 1e-12);
  EXPECT_NEAR(m.openings[0].radius_m, R - t, 1e-12);
}

TEST(ProceduralObjectsTest, MugPartsLieWhereTheyShould) {
  MugParams p;  // defaults: r 4.0 -> 4.2 cm, h 10 cm, wall 4 mm
  const LabelledMesh m = MakeMug(p);
  for (std::size_t i = 0; i < m.mesh.triangles.size(); ++i) {
    const auto& t = m.mesh.triangles[i];
    const Eigen::Vector3d c = (m.mesh.vertices[t[0]] + m.mesh.vertices[t[1]] + m.mesh.vertices[t[2]]) / 3.0;
    if (m.labels[i] == PartLabel::kHandle) {
      EXPECT_GT(c.x(), p.radius_bottom_m - p.wall_m);  // from inside the wall outward (+x)
      EXPECT_LT(std::abs(c.y()), p.handle_radius_m + 1e-9);
    }
    if (m.labels[i] == PartLabel::kOpening) { EXPECT_GE(c.z(), p.height_m - p.opening_band_m - 1e-9); }
  }
  // The handle reaches out by about reach + radius beyond the wall.
  const Eigen::AlignedBox3d box = MeshBounds(m.mesh);
  EXPECT_GT(box.max().x(), p.radius_bottom_m + p.handle_reach_m - 0.002);
}

TEST(ProceduralObjectsTest, KnifeHandleIsBehindTheBlade) {
  const LabelledMesh m = MakeKnife(KnifeParams{});
  for (std::size_t i = 0; i < m.mesh.triangles.size(); ++i) {
    const auto& t = m.mesh.triangles[i];
    const double x = (m.mesh.vertices[t[0]].x() + m.mesh.vertices[t[1]].x() + m.mesh.vertices[t[2]].x()) / 3.0;
    if (m.labels[i] == PartLabel::kHandle) { EXPECT_LE(x, 1e-9); }
    if (m.labels[i] == PartLabel::kBlade) { EXPECT_GE(x, -0.01 - 1e-9); }
  }
}

TEST(LabelledSurfaceTest, SamplesLieOnTheirTrianglesAndCoverEveryPart) {
  const LabelledMesh m = *RandomObject(ObjectClass::kScrewdriver, 3);
  const auto samples = SampleLabelledSurface(m, 0.003, 50, 100000, 9);
  std::map<PartLabel, int> counts;
  for (const auto& s : samples) {
    const auto& t = m.mesh.triangles[s.triangle];
    const Eigen::Vector3d q =
        ClosestPointOnTriangle(s.p_O, m.mesh.vertices[t[0]], m.mesh.vertices[t[1]], m.mesh.vertices[t[2]]);
    ASSERT_LT((q - s.p_O).norm(), 1e-12);
    ASSERT_EQ(s.label, m.labels[s.triangle]);
    ++counts[s.label];
  }
  for (PartLabel l : PartsOf(m)) {
    EXPECT_GE(counts[l], 50) << PartLabelName(l);
    // Area-proportional above the floor: n_l = max(50, ceil(A_l / spacing^2)).
    EXPECT_EQ(counts[l], std::max<int>(50, static_cast<int>(std::ceil(PartArea(m, l) / (0.003 * 0.003)))));
  }
  const auto capped = SampleLabelledSurface(m, 0.0005, 1, 2000, 9);
  EXPECT_LE(capped.size(), 2000u);
  EXPECT_GT(capped.size(), 1500u);
}

TEST(LabelledSurfaceTest, ToSimObjectPreparesWithTheMeshMass) {
  const LabelledMesh m = *RandomObject(ObjectClass::kMug, 5);
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  X_CO.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  auto object = ToSimObject(m, X_CO);
  ASSERT_TRUE(object.ok()) << object.status();
  EXPECT_EQ(object->type, ShapeType::kMesh);
  EXPECT_EQ(object->position_CO, X_CO.translation());
  auto prepared = PrepareObject(*object, ObjectLimits{});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_FALSE(prepared->mesh_was_flipped);
  EXPECT_NEAR(prepared->mass.mass_kg, LabelledMeshMass(m).mass_kg, 1e-9);
  EXPECT_FALSE(ToSimObject(m, X_CO, -1.0).ok());
  EXPECT_FALSE(ToSimObject(m, X_CO, std::nullopt, -0.1).ok());
  LabelledMesh broken = m;
  broken.labels.pop_back();
  EXPECT_FALSE(ToSimObject(broken).ok());
}

void ExpectSameMesh(const LabelledMesh& a, const LabelledMesh& b, double tol) {
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles.size(), b.mesh.triangles.size());
  for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) {
    ASSERT_LE((a.mesh.vertices[i] - b.mesh.vertices[i]).cwiseAbs().maxCoeff(), tol) << i;
  }
  std::multiset<std::pair<std::array<std::uint32_t, 3>, PartLabel>> ta, tb;  // OBJ regroups faces by label
  for (std::size_t i = 0; i < a.mesh.triangles.size(); ++i) {
    ta.insert({a.mesh.triangles[i], a.labels[i]});
    tb.insert({b.mesh.triangles[i], b.labels[i]});
  }
  EXPECT_EQ(ta, tb);
  EXPECT_EQ(a.object_class, b.object_class);
  for (int l = 0; l < static_cast<int>(PartLabel::kTable); ++l) EXPECT_EQ(a.part_rgb[l], b.part_rgb[l]) << l;
  EXPECT_EQ(a.density_kg_m3, b.density_kg_m3);
  ASSERT_EQ(a.openings.size(), b.openings.size());
  for (std::size_t i = 0; i < a.openings.size(); ++i) {
    EXPECT_LE((a.openings[i].center - b.openings[i].center).cwiseAbs().maxCoeff(), tol) << i;
    EXPECT_LE((a.openings[i].normal - b.openings[i].normal).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_NEAR(a.openings[i].radius_m, b.openings[i].radius_m, tol) << i;
  }
}

TEST(MeshIoTest, PlyAndObjRoundTripLabelsColoursAndClass) {
  const LabelledMesh m = *RandomObject(ObjectClass::kHammer, 11);
  const std::string ply = TempPath("hammer.ply"), obj = TempPath("hammer.OBJ");
  ASSERT_TRUE(WriteMeshFile(ply, m).ok());
  ASSERT_TRUE(WriteMeshFile(obj, m).ok());
  auto a = ReadMeshFile(ply);
  ASSERT_TRUE(a.ok()) << a.status();
  ExpectSameMesh(m, *a, 0.0);  // double coordinates: exact
  auto b = ReadMeshFile(obj);
  ASSERT_TRUE(b.ok()) << b.status();
  ExpectSameMesh(m, *b, 1e-9);
}

// The shake test and the teacher read more than the surface: eval (client/eval_command.cc)
// rebuilds both from gen-data's mesh files, so a mug must come back with its density (2000
// kg/m^3, not LabelledMesh's 500) and its opening (the pouring rule's disc).
TEST(MeshIoTest, DensityAndOpeningsRoundTrip) {
  const LabelledMesh mug = *RandomObject(ObjectClass::kMug, 5);
  ASSERT_EQ(mug.openings.size(), 1u);
  ASSERT_EQ(mug.density_kg_m3, DefaultDensity(ObjectClass::kMug));
  LabelledMesh odd = mug;
  odd.density_kg_m3 = 1234.5678;  // not a class default: it must come from the file
  odd.openings.push_back({Eigen::Vector3d(0.01, -0.02, 0.03), Eigen::Vector3d(0.6, 0.0, 0.8), 0.0125});
  for (const char* ext : {".ply", ".obj"}) {
    const std::string path = TempPath(absl::StrCat("odd_mug", ext));
    ASSERT_TRUE(WriteMeshFile(path, odd).ok());
    auto back = ReadMeshFile(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->density_kg_m3, 1234.5678) << ext;
    ExpectSameMesh(odd, *back, std::string(ext) == ".ply" ? 0.0 : 1e-9);
    // Scale and grounding move the openings with the surface.
    MeshReadOptions scaled;
    scaled.scale = 2.0;
    scaled.rest_on_ground = true;
    auto big = ReadMeshFile(path, scaled);
    ASSERT_TRUE(big.ok()) << big.status();
    ASSERT_EQ(big->openings.size(), 2u);
    EXPECT_NEAR(big->openings[1].radius_m, 0.025, 1e-12);
    EXPECT_NEAR(big->openings[1].center.x(), 0.02, 1e-12);
    const double min_z = 2.0 * MeshBounds(odd.mesh).min().z();
    EXPECT_NEAR(big->openings[1].center.z(), 0.06 - min_z, 1e-12);
  }
}

TEST(MeshIoTest, FilesWithoutADensityGetTheirClassDefault) {
  // A graspd file written before the density comment: class comment, no density.
  const std::string tetra_faces =
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
      "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string head = "ply\nformat ascii 1.0\n";
  const std::string vertex = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n";
  auto hammer = ParsePly(head + "comment graspd_class hammer\n" + vertex + tetra_faces);
  ASSERT_TRUE(hammer.ok()) << hammer.status();
  EXPECT_EQ(hammer->density_kg_m3, DefaultDensity(ObjectClass::kHammer));
  auto unknown = ParsePly(head + vertex + tetra_faces);
  ASSERT_TRUE(unknown.ok()) << unknown.status();
  EXPECT_EQ(unknown->density_kg_m3, LabelledMesh{}.density_kg_m3);
  auto given = ParsePly(head + "comment graspd_class hammer\ncomment graspd_density 700\n" + vertex + tetra_faces);
  ASSERT_TRUE(given.ok()) << given.status();
  EXPECT_EQ(given->density_kg_m3, 700.0);
  // Malformed density or opening: an error naming the line and the text, never a silent default.
  for (const std::string bad : {"comment graspd_density -3", "comment graspd_density heavy",
                                "comment graspd_opening 0 0 0 0 0 0 0.01", "comment graspd_opening 0 0 0 0 0 1"}) {
    auto r = ParsePly(head + bad + "\n" + vertex + tetra_faces, {}, "t.ply");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(r.status().message()), ::testing::HasSubstr("t.ply: header line 3"));
    EXPECT_THAT(std::string(r.status().message()), ::testing::HasSubstr(bad.substr(8))) << r.status();
  }
}

TEST(MeshIoTest, AsciiPlyWithQuadsScaleAndGround) {
  // A unit cube in mm with 6 quads, one face labelled "cap" (3).
  const std::string ply =
      "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 6\nproperty list uchar int vertex_indices\n"
      "property int label\nend_header\n"
      "0 0 -5 1\n10 0 -5 1\n10 10 -5 1\n0 10 -5 1\n0 0 5 1\n10 0 5 1\n10 10 5 1\n0 10 5 1\n"
      "4 0 3 2 1 0\n4 4 5 6 7 3\n4 0 1 5 4 0\n4 1 2 6 5 0\n4 2 3 7 6 0\n4 3 0 4 7 0\n";
  MeshReadOptions o;
  o.scale = 0.001;
  o.rest_on_ground = true;
  auto m = ParsePly(ply, o);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_triangles(), 12u);
  EXPECT_EQ(CountOpenOrInconsistentEdges(m->mesh), 0u);
  EXPECT_NEAR(LabelledMeshMass(*m).volume_m3, 1e-6, 1e-15);
  EXPECT_NEAR(MeshBounds(m->mesh).min().z(), 0.0, 1e-12);
  EXPECT_EQ(std::count(m->labels.begin(), m->labels.end(), PartLabel::kCap), 2);
}

TEST(MeshIoTest, ObjWithNegativeIndicesSlashesAndPartGroups) {
  const std::string obj =
      "# a tetrahedron\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
      "usemtl handle\nf 1//1 3//1 2//1\nf -4/1/1 -3/1/1 -1/1/1\ng blade\nf 1 4 3\no thing\nf 2 3 4\n";
  auto m = ParseObj(obj);
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->num_triangles(), 4u);
  EXPECT_EQ(m->labels, (std::vector<PartLabel>{PartLabel::kHandle, PartLabel::kHandle, PartLabel::kBlade,
                                               PartLabel::kBody}));
  EXPECT_EQ(CountOpenOrInconsistentEdges(m->mesh), 0u);
  EXPECT_NEAR(LabelledMeshMass(*m).volume_m3, 1.0 / 6.0, 1e-12);
}

TEST(MeshIoTest, ErrorsNameTheProblem) {
  auto missing = ReadMeshFile(TempPath("does_not_exist.ply"));
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadMeshFile(TempPath("x.stl")).status().code(), absl::StatusCode::kInvalidArgument);
  auto range = ParseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.status().message().find("out of range"), std::string::npos) << range.status();
  EXPECT_NE(range.status().message().find("line 4"), std::string::npos) << range.status();
  auto bad_vertex = ParseObj("v 0 zero 0\n");
  EXPECT_NE(bad_vertex.status().message().find("line 1"), std::string::npos);
  EXPECT_FALSE(ParseObj("v 0 0 0\n").ok());  // no faces
  EXPECT_FALSE(ParsePly("plx\n").ok());
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  auto truncated = ParsePly(header + std::string(20, '\0'));
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.status().message().find("truncated"), std::string::npos) << truncated.status();
  auto label = ParsePly(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty uchar label\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 200\n");
  ASSERT_FALSE(label.ok());
  EXPECT_NE(label.status().message().find("label 200"), std::string::npos) << label.status();
  MeshReadOptions small;
  small.max_vertices = 2;
  EXPECT_FALSE(ParseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", small).ok());
}

TEST(MeshIoTest, BigEndianBinaryPly) {
  std::string ply =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  auto put_be = [&](const void* p, int n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (int i = n - 1; i >= 0; --i) ply.push_back(static_cast<char>(b[i]));  // little-endian host
  };
  for (double v : {0.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 0.5, 0.0}) put_be(&v, 8);
  ply.push_back(3);
  for (std::uint32_t i : {0u, 1u, 2u}) put_be(&i, 4);
  auto m = ParsePly(ply);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->mesh.vertices[1], Eigen::Vector3d(0.25, 0, 0));
  EXPECT_EQ(m->mesh.vertices[2], Eigen::Vector3d(0, 0.5, 0));
}

}  // namespace
}  // namespace graspd::sim
