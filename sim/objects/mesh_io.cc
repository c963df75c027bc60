#include "sim/objects/mesh_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "sim/objects/procedural_objects.h"

namespace graspd::sim {
namespace {

std::string S(std::string_view v) { return std::string(v); }

absl::Status Bad(std::string_view name, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(S(name), ": ", what));
}

/// Comment payloads (tokens after the keyword) that WriteMeshFile writes:
///   graspd_class NAME, graspd_part_rgb PART r g b   (unparsable ones are skipped, as before)
///   graspd_density RHO                              (kg/m^3, finite and > 0)
///   graspd_opening cx cy cz nx ny nz r              (an Opening: centre, normal, radius [m])
/// Density and openings change what the shake test and the teacher compute, so a malformed one
/// is an error rather than a silent default.
absl::Status ApplyGraspdComment(const std::vector<std::string>& tok, LabelledMesh* m, bool* saw_density) {
  if (tok.size() == 2 && tok[0] == "graspd_class") {
    if (auto c = ParseObjectClass(tok[1]); c.ok()) m->object_class = *c;
  } else if (tok.size() == 5 && tok[0] == "graspd_part_rgb") {
    const auto label = ParsePartLabel(tok[1]);
    int rgb[3];
    if (!label) return absl::OkStatus();
    for (int i = 0; i < 3; ++i) {
      if (!absl::SimpleAtoi(tok[2 + i], &rgb[i]) || rgb[i] < 0 || rgb[i] > 255) return absl::OkStatus();
    }
    m->part_rgb[static_cast<std::size_t>(*label)] = {static_cast<std::uint8_t>(rgb[0]),
                                                     static_cast<std::uint8_t>(rgb[1]),
                                                     static_cast<std::uint8_t>(rgb[2])};
  } else if (!tok.empty() && tok[0] == "graspd_density") {
    double rho = 0.0;
    if (tok.size() != 2 || !absl::SimpleAtod(tok[1], &rho) || !std::isfinite(rho) || rho <= 0.0) {
      return absl::InvalidArgumentError(absl::StrCat("bad graspd_density '", absl::StrJoin(tok, " "),
                                                     "' (want one finite density > 0 in kg/m^3)"));
    }
    m->density_kg_m3 = rho;
    *saw_density = true;
  } else if (!tok.empty() && tok[0] == "graspd_opening") {
    double v[7];
    bool ok = tok.size() == 8;
    for (int i = 0; ok && i < 7; ++i) ok = absl::SimpleAtod(tok[1 + i], &v[i]) && std::isfinite(v[i]);
    const Eigen::Vector3d normal(v[3], v[4], v[5]);
    if (!ok || !(normal.norm() > 1e-9) || !(v[6] > 0.0)) {
      return absl::InvalidArgumentError(absl::StrCat("bad graspd_opening '", absl::StrJoin(tok, " "),
                                                     "' (want cx cy cz nx ny nz r: finite, a non-zero normal, r > 0)"));
    }
    m->openings.push_back({Eigen::Vector3d(v[0], v[1], v[2]), normal.normalized(), v[6]});
  }
  return absl::OkStatus();
}

std::vector<std::string> Tokens(std::string_view line) {
  std::vector<std::string> out;
  for (absl::string_view t : absl::StrSplit(absl::string_view(line.data(), line.size()), absl::ByAnyChar(" \t\r"),
                                            absl::SkipEmpty())) {
    out.emplace_back(t);
  }
  return out;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void DefaultColors(LabelledMesh* m) {
  for (auto& c : m->part_rgb) c = {180, 180, 180};
}

/// Scale and grounding apply to the openings too. A file with a graspd_class but no
/// graspd_density (WriteMeshFile before 2026-12-24) is one of our procedural objects: it gets its
/// class's density (DefaultDensity), as gen-data simulated it, not LabelledMesh's 500 kg/m^3.
absl::Status Finish(LabelledMesh* m, const MeshReadOptions& o, std::string_view name, bool saw_density) {
  if (m->mesh.triangles.empty()) return Bad(name, "the mesh has no faces");
  for (auto& v : m->mesh.vertices) v *= o.scale;
  for (auto& op : m->openings) {
    op.center *= o.scale;
    op.radius_m *= o.scale;
  }
  if (o.rest_on_ground && !m->mesh.vertices.empty()) {
    double min_z = m->mesh.vertices[0].z();
    for (const auto& v : m->mesh.vertices) min_z = std::min(min_z, v.z());
    for (auto& v : m->mesh.vertices) v.z() -= min_z;
    for (auto& op : m->openings) op.center.z() -= min_z;
  }
  if (!saw_density && m->object_class != ObjectClass::kUnknown) m->density_kg_m3 = DefaultDensity(m->object_class);
  if (auto s = ValidateLabelledMesh(*m); !s.ok()) return Bad(name, std::string(s.message()));
  return absl::OkStatus();
}

/// Appends the fan triangulation of polygon `idx`; checks the range.
absl::Status AddPolygon(const std::vector<long long>& idx, PartLabel label, std::size_t num_vertices,
                        const MeshReadOptions& o, std::string_view name, const std::string& where, LabelledMesh* m) {
  if (idx.size() < 3) return Bad(name, absl::StrCat(where, ": a face needs >= 3 vertices, got ", idx.size()));
  for (long long i : idx) {
    if (i < 0 || static_cast<std::size_t>(i) >= num_vertices) {
      return Bad(name, absl::StrCat(where, ": vertex index ", i, " out of range [0, ", num_vertices, ")"));
    }
  }
  for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
    if (m->mesh.triangles.size() >= o.max_triangles) {
      return Bad(name, absl::StrCat("more than max_triangles = ", o.max_triangles, " triangles"));
    }
    m->mesh.triangles.push_back({static_cast<std::uint32_t>(idx[0]), static_cast<std::uint32_t>(idx[k]),
                                 static_cast<std::uint32_t>(idx[k + 1])});
    m->labels.push_back(label);
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------- PLY
enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(const std::string& s, PlyType* t) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},     {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},   {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16}, {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},   {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, v] : kTypes) {
    if (s == n) {
      *t = v;
      return true;
    }
  }
  return false;
}

int PlySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  PlyType type = PlyType::kFloat32;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

/// Sequential reader of PLY scalars from an ascii token stream or a binary buffer.
class PlyReader {
 public:
  PlyReader(std::string_view body, bool ascii, bool big_endian)
      : body_(body), ascii_(ascii), big_endian_(big_endian) {}

  bool Read(PlyType t, double* out) {
    if (ascii_) {
      while (pos_ < body_.size() && std::isspace(static_cast<unsigned char>(body_[pos_]))) ++pos_;
      std::size_t end = pos_;
      while (end < body_.size() && !std::isspace(static_cast<unsigned char>(body_[end]))) ++end;
      if (end == pos_) return false;
      const bool ok = absl::SimpleAtod(absl::string_view(body_.data() + pos_, end - pos_), out);
      pos_ = end;
      return ok;
    }
    const int n = PlySize(t);
    if (pos_ + n > body_.size()) return false;
    unsigned char b[8];
    std::memcpy(b, body_.data() + pos_, n);
    pos_ += n;
    const bool host_little = [] { const std::uint16_t x = 1; return *reinterpret_cast<const unsigned char*>(&x) == 1; }();
    if (big_endian_ == host_little) std::reverse(b, b + n);
    switch (t) {
      case PlyType::kInt8: { std::int8_t v; std::memcpy(&v, b, 1); *out = v; break; }
      case PlyType::kUint8: { std::uint8_t v; std::memcpy(&v, b, 1); *out = v; break; }
      case PlyType::kInt16: { std::int16_t v; std::memcpy(&v, b, 2); *out = v; break; }
      case PlyType::kUint16: { std::uint16_t v; std::memcpy(&v, b, 2); *out = v; break; }
      case PlyType::kInt32: { std::int32_t v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kUint32: { std::uint32_t v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, b, 4); *out = v; break; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, b, 8); *out = v; break; }
    }
    return true;
  }

 private:
  std::string_view body_;
  bool ascii_;
  bool big_endian_;
  std::size_t pos_ = 0;
};

}  // namespace

absl::StatusOr<LabelledMesh> ParsePly(std::string_view content, const MeshReadOptions& o, std::string_view name) {
  LabelledMesh m;
  bool saw_density = false;
  DefaultColors(&m);
  // Header: lines up to "end_header".
  std::size_t pos = 0;
  std::vector<PlyElement> elements;
  std::string format;
  bool saw_magic = false, saw_end = false;
  int line_no = 0;
  while (pos < content.size()) {
    std::size_t eol = content.find('\n', pos);
    if (eol == std::string_view::npos) eol = content.size();
    const std::string_view line = content.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::vector<std::string> tok = Tokens(line);
    if (!saw_magic) {
      if (tok.size() != 1 || tok[0] != "ply") return Bad(name, "not a PLY file (first line is not 'ply')");
      saw_magic = true;
      continue;
    }
    if (tok.empty()) continue;
    const std::string where = absl::StrCat("header line ", line_no);
    if (tok[0] == "end_header") {
      saw_end = true;
      break;
    } else if (tok[0] == "format") {
      if (tok.size() < 2) return Bad(name, where + ": format without a value");
      format = tok[1];
    } else if (tok[0] == "comment" || tok[0] == "obj_info") {
      if (auto s = ApplyGraspdComment(std::vector<std::string>(tok.begin() + 1, tok.end()), &m, &saw_density);
          !s.ok()) {
        return Bad(name, absl::StrCat(where, ": ", s.message()));
      }
    } else if (tok[0] == "element") {
      std::size_t count = 0;
      if (tok.size() != 3 || !absl::SimpleAtoi(tok[2], &count)) return Bad(name, where + ": bad element line");
      elements.push_back({tok[1], count, {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) return Bad(name, where + ": property before any element");
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.is_list = true;
        if (!ParsePlyType(tok[2], &p.count_type) || !ParsePlyType(tok[3], &p.type)) {
          return Bad(name, where + ": unknown list type");
        }
        p.name = tok[4];
      } else if (tok.size() == 3) {
        if (!ParsePlyType(tok[1], &p.type)) return Bad(name, absl::StrCat(where, ": unknown type '", tok[1], "'"));
        p.name = tok[2];
      } else {
        return Bad(name, where + ": bad property line");
      }
      elements.back().properties.push_back(p);
    } else {
      return Bad(name, absl::StrCat(where, ": unexpected '", tok[0], "'"));
    }
  }
  if (!saw_end) return Bad(name, "PLY header has no end_header");
  const bool ascii = format == "ascii";
  if (!ascii && format != "binary_little_endian" && format != "binary_big_endian") {
    return Bad(name, absl::StrCat("unsupported PLY format '", format, "'"));
  }
  PlyReader reader(content.substr(std::min(pos, content.size())), ascii, format == "binary_big_endian");
  bool have_vertices = false;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") {
      int ix = -1, iy = -1, iz = -1;
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        if (e.properties[i].name == "x") ix = static_cast<int>(i);
        if (e.properties[i].name == "y") iy = static_cast<int>(i);
        if (e.properties[i].name == "z") iz = static_cast<int>(i);
      }
      if (ix < 0 || iy < 0 || iz < 0) return Bad(name, "PLY vertex element lacks x, y or z");
      if (e.count > o.max_vertices) {
        return Bad(name, absl::StrCat(e.count, " vertices exceed max_vertices = ", o.max_vertices));
      }
      m.mesh.vertices.reserve(e.count);
      have_vertices = true;
    }
    for (std::size_t r = 0; r < e.count; ++r) {
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      std::vector<long long> idx;
      double label_value = 0.0;
      bool has_label = false;
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const PlyProperty& p = e.properties[pi];
        if (p.is_list) {
          double n = 0.0;
          if (!reader.Read(p.count_type, &n) || n < 0 || n > 1e6) {
            return Bad(name, absl::StrCat("element ", e.name, " ", r, ": truncated or bad list count"));
          }
          const bool keep = e.name == "face" && (p.name == "vertex_indices" || p.name == "vertex_index");
          for (int k = 0; k < static_cast<int>(n); ++k) {
            double value = 0.0;
            if (!reader.Read(p.type, &value)) {
              return Bad(name, absl::StrCat("element ", e.name, " ", r, ": truncated list"));
            }
            if (keep) idx.push_back(static_cast<long long>(value));
          }
          continue;
        }
        double value = 0.0;
        if (!reader.Read(p.type, &value)) {
          return Bad(name, absl::StrCat("element ", e.name, " ", r, ": truncated data (property ", p.name, ")"));
        }
        if (e.name == "vertex") {
          if (p.name == "x") v.x() = value;
          if (p.name == "y") v.y() = value;
          if (p.name == "z") v.z() = value;
        } else if (e.name == "face" && p.name == "label") {
          label_value = value;
          has_label = true;
        }
      }
      if (e.name == "vertex") {
        if (!v.allFinite()) return Bad(name, absl::StrCat("vertex ", r, " is not finite"));
        m.mesh.vertices.push_back(v);
      } else if (e.name == "face") {
        PartLabel label = PartLabel::kBody;
        if (has_label) {
          if (label_value < 0 || label_value >= static_cast<double>(PartLabel::kTable)) {
            return Bad(name, absl::StrCat("face ", r, ": label ", label_value, " is not a part label"));
          }
          label = static_cast<PartLabel>(static_cast<int>(label_value));
        }
        // Faces before the vertex element (legal, rare): the range is checked by Finish instead.
        const std::size_t range = have_vertices ? m.mesh.vertices.size() : std::numeric_limits<std::uint32_t>::max();
        if (auto s = AddPolygon(idx, label, range, o, name, absl::StrCat("face ", r), &m);
            !s.ok()) {
          return s;
        }
      }
    }
  }
  if (!have_vertices) return Bad(name, "PLY file has no vertex element");
  if (auto s = Finish(&m, o, name, saw_density); !s.ok()) return s;
  return m;
}

absl::StatusOr<LabelledMesh> ParseObj(std::string_view content, const MeshReadOptions& o, std::string_view name) {
  LabelledMesh m;
  bool saw_density = false;
  DefaultColors(&m);
  PartLabel label = PartLabel::kBody;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < content.size()) {
    std::size_t eol = content.find('\n', pos);
    if (eol == std::string_view::npos) eol = content.size();
    const std::string_view line = content.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::vector<std::string> tok = Tokens(line);
    if (tok.empty()) continue;
    const std::string where = absl::StrCat("line ", line_no);
    if (tok[0][0] == '#') {
      std::vector<std::string> rest(tok.begin() + 1, tok.end());
      if (tok[0].size() > 1) rest.insert(rest.begin(), tok[0].substr(1));
      if (auto s = ApplyGraspdComment(rest, &m, &saw_density); !s.ok()) {
        return Bad(name, absl::StrCat(where, ": ", s.message()));
      }
    } else if (tok[0] == "v") {
      Eigen::Vector3d v;
      if (tok.size() < 4 || !absl::SimpleAtod(tok[1], &v.x()) || !absl::SimpleAtod(tok[2], &v.y()) ||
          !absl::SimpleAtod(tok[3], &v.z()) || !v.allFinite()) {
        return Bad(name, where + ": bad vertex (need 'v x y z' with finite numbers)");
      }
      if (m.mesh.vertices.size() >= o.max_vertices) {
        return Bad(name, absl::StrCat("more than max_vertices = ", o.max_vertices, " vertices"));
      }
      m.mesh.vertices.push_back(v);
    } else if (tok[0] == "f") {
      std::vector<long long> idx;
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string first = tok[k].substr(0, tok[k].find('/'));
        long long i = 0;
        if (!absl::SimpleAtoi(first, &i) || i == 0) {
          return Bad(name, absl::StrCat(where, ": bad face index '", tok[k], "'"));
        }
        // OBJ indices are 1-based; negative ones count back from the last vertex read so far.
        idx.push_back(i > 0 ? i - 1 : static_cast<long long>(m.mesh.vertices.size()) + i);
      }
      if (auto s = AddPolygon(idx, label, m.mesh.vertices.size(), o, name, where, &m); !s.ok()) return s;
    } else if (tok[0] == "usemtl" || tok[0] == "g" || tok[0] == "o") {
      label = PartLabel::kBody;
      if (tok.size() >= 2) {
        if (auto l = ParsePartLabel(absl::AsciiStrToLower(tok.back())); l && *l != PartLabel::kTable && *l != PartLabel::kNone) {
          label = *l;
        }
      }
    }
  }
  if (auto s = Finish(&m, o, name, saw_density); !s.ok()) return s;
  return m;
}

absl::StatusOr<LabelledMesh> ReadMeshFile(const std::string& path, const MeshReadOptions& options) {
  const std::string lower = absl::AsciiStrToLower(path);
  const bool ply = absl::EndsWith(lower, ".ply"), obj = absl::EndsWith(lower, ".obj");
  if (!ply && !obj) return absl::InvalidArgumentError(absl::StrCat(path, ": unknown mesh extension (want .ply or .obj)"));
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string content = ss.str();
  return ply ? ParsePly(content, options, path) : ParseObj(content, options, path);
}

absl::Status WriteMeshFile(const std::string& path, const LabelledMesh& mesh) {
  if (auto s = ValidateLabelledMesh(mesh); !s.ok()) return s;
  const std::string lower = absl::AsciiStrToLower(path);
  const bool ply = absl::EndsWith(lower, ".ply"), obj = absl::EndsWith(lower, ".obj");
  if (!ply && !obj) return absl::InvalidArgumentError(absl::StrCat(path, ": unknown mesh extension (want .ply or .obj)"));
  std::ofstream out(path, std::ios::binary);
  if (!out) return absl::InternalError(absl::StrCat(path, ": cannot open for writing"));
  std::string colors;
  for (int l = 0; l < static_cast<int>(PartLabel::kTable); ++l) {
    const Rgb& c = mesh.part_rgb[l];
    colors += absl::StrCat(ply ? "comment" : "#", " graspd_part_rgb ", S(PartLabelName(static_cast<PartLabel>(l))),
                           " ", c[0], " ", c[1], " ", c[2], "\n");
  }
  const std::string cls = absl::StrCat(ply ? "comment" : "#", " graspd_class ", S(ObjectClassName(mesh.object_class)), "\n");
  // What the shake test and the teacher need beyond the surface: density and openings, in the
  // shortest text that reads back to the same doubles.
  std::string extra = absl::StrCat(ply ? "comment" : "#", " graspd_density ", Num(mesh.density_kg_m3), "\n");
  for (const Opening& op : mesh.openings) {
    extra += absl::StrCat(ply ? "comment" : "#", " graspd_opening ", Num(op.center.x()), " ", Num(op.center.y()), " ",
                          Num(op.center.z()), " ", Num(op.normal.x()), " ", Num(op.normal.y()), " ",
                          Num(op.normal.z()), " ", Num(op.radius_m), "\n");
  }
  if (ply) {
    out << "ply\nformat binary_little_endian 1.0\n" << cls << colors << extra << "element vertex " << mesh.mesh.vertices.size()
        << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << mesh.mesh.triangles.size()
        << "\nproperty list uchar int vertex_indices\nproperty uchar label\nend_header\n";
    for (const auto& v : mesh.mesh.vertices) {
      const double xyz[3] = {v.x(), v.y(), v.z()};
      out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));  // little-endian hosts only (x86/arm64)
    }
    for (std::size_t i = 0; i < mesh.mesh.triangles.size(); ++i) {
      const std::uint8_t n = 3, label = static_cast<std::uint8_t>(mesh.labels[i]);
      const std::int32_t idx[3] = {static_cast<std::int32_t>(mesh.mesh.triangles[i][0]),
                                   static_cast<std::int32_t>(mesh.mesh.triangles[i][1]),
                                   static_cast<std::int32_t>(mesh.mesh.triangles[i][2])};
      out.write(reinterpret_cast<const char*>(&n), 1);
      out.write(reinterpret_cast<const char*>(idx), sizeof(idx));
      out.write(reinterpret_cast<const char*>(&label), 1);
    }
  } else {
    out << cls << colors << extra;
    char buf[128];
    for (const auto& v : mesh.mesh.vertices) {
      std::snprintf(buf, sizeof(buf), "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
      out << buf;
    }
    for (int l = 0; l < static_cast<int>(PartLabel::kTable); ++l) {
      bool any = false;
      for (std::size_t i = 0; i < mesh.mesh.triangles.size(); ++i) {
        if (static_cast<int>(mesh.labels[i]) != l) continue;
        if (!any) out << "usemtl " << PartLabelName(static_cast<PartLabel>(l)) << "\n";
        any = true;
        const auto& t = mesh.mesh.triangles[i];
        out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
      }
    }
  }
  out.flush();
  if (!out) return absl::InternalError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

}  // namespace graspd::sim
