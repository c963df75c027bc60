#include "grasp/io/cloud_io.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <optional>
#include <sstream>

#include <sys/stat.h>
#include <vector>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"

namespace grasp {
namespace {

enum class Format { kPcd, kPly, kXyz, kUnknown };

Format FormatOf(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos) return Format::kUnknown;
  const std::string ext = absl::AsciiStrToLower(path.substr(dot + 1));
  if (ext == "pcd") return Format::kPcd;
  if (ext == "ply") return Format::kPly;
  if (ext == "xyz") return Format::kXyz;
  return Format::kUnknown;
}

absl::Status UnknownFormat(const std::string& path) {
  return absl::InvalidArgumentError(
      absl::StrCat("cloud file '", path, "': unknown extension (expected .pcd, .ply or .xyz)"));
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

/// One scalar of a PCLPointCloud2 field, as double.
double ReadScalar(const std::uint8_t* p, std::uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::UINT8: { std::uint8_t v; std::memcpy(&v, p, 1); return v; }
    case pcl::PCLPointField::INT16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
    case pcl::PCLPointField::INT32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    default: return std::nan("");
  }
}

std::size_t ScalarSize(std::uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8: case pcl::PCLPointField::UINT8: return 1;
    case pcl::PCLPointField::INT16: case pcl::PCLPointField::UINT16: return 2;
    case pcl::PCLPointField::INT32: case pcl::PCLPointField::UINT32: case pcl::PCLPointField::FLOAT32: return 4;
    case pcl::PCLPointField::FLOAT64: return 8;
    default: return 0;
  }
}

const pcl::PCLPointField* FindField(const pcl::PCLPointCloud2& c, absl::string_view name) {
  for (const auto& f : c.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

/// PCLPointCloud2 -> PointCloud, reading fields by offset so that any field layout works.
absl::StatusOr<PointCloud> FromBlob(const std::string& path, const pcl::PCLPointCloud2& blob,
                                    const Eigen::Vector4f& origin) {
  const pcl::PCLPointField* fx = FindField(blob, "x");
  const pcl::PCLPointField* fy = FindField(blob, "y");
  const pcl::PCLPointField* fz = FindField(blob, "z");
  if (!fx || !fy || !fz) {
    return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "': no x/y/z fields"));
  }
  const pcl::PCLPointField* frgb = FindField(blob, "rgb");
  if (!frgb) frgb = FindField(blob, "rgba");
  const pcl::PCLPointField* fnx = FindField(blob, "normal_x");
  const pcl::PCLPointField* fny = FindField(blob, "normal_y");
  const pcl::PCLPointField* fnz = FindField(blob, "normal_z");
  const bool has_normals = fnx && fny && fnz;

  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  const std::size_t step = blob.point_step;
  // Every field must fit in a point, and the data must hold n points.
  for (const pcl::PCLPointField* f : {fx, fy, fz, frgb, fnx, fny, fnz}) {
    if (!f) continue;
    const std::size_t size = ScalarSize(f->datatype);
    if (size == 0 || f->offset + size > step) {
      return absl::InvalidArgumentError(
          absl::StrCat("cloud file '", path, "': field '", f->name, "' does not fit the point layout"));
    }
  }
  if (frgb && ScalarSize(frgb->datatype) != 4) {
    return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "': rgb field is not 4 bytes"));
  }
  if (blob.data.size() < n * step || (blob.height > 1 && blob.row_step < blob.width * step)) {
    return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "': ", blob.data.size(),
                                                   " data bytes for ", n, " points of ", step, " bytes"));
  }

  PointCloud cloud;
  cloud.points.resize(n);
  if (frgb) cloud.rgb.resize(n);
  if (has_normals) cloud.normals.resize(n);
  std::size_t k = 0;
  for (std::uint32_t r = 0; r < blob.height; ++r) {
    for (std::uint32_t c = 0; c < blob.width; ++c, ++k) {
      const std::uint8_t* p = blob.data.data() + static_cast<std::size_t>(r) * blob.row_step + c * step;
      cloud.points[k] = Eigen::Vector3d(ReadScalar(p + fx->offset, fx->datatype), ReadScalar(p + fy->offset, fy->datatype),
                                        ReadScalar(p + fz->offset, fz->datatype))
                            .cast<float>();
      if (frgb) {
        // Packed 0x00RRGGBB whatever the declared 4-byte type (PCL stores it as a float's bits).
        std::uint32_t packed;
        std::memcpy(&packed, p + frgb->offset, 4);
        cloud.rgb[k] = {static_cast<std::uint8_t>((packed >> 16) & 0xff), static_cast<std::uint8_t>((packed >> 8) & 0xff),
                        static_cast<std::uint8_t>(packed & 0xff)};
      }
      if (has_normals) {
        cloud.normals[k] = Eigen::Vector3d(ReadScalar(p + fnx->offset, fnx->datatype),
                                           ReadScalar(p + fny->offset, fny->datatype),
                                           ReadScalar(p + fnz->offset, fnz->datatype))
                               .cast<float>();
      }
    }
  }
  cloud.viewpoint = origin.head<3>();
  if (!cloud.viewpoint.allFinite()) cloud.viewpoint.setZero();
  return cloud;
}

absl::StatusOr<PointCloud> ReadXyz(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open cloud file '", path, "'"));
  PointCloud cloud;
  std::string line;
  int values_per_line = 0;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const absl::string_view s = absl::StripAsciiWhitespace(line);
    if (s.empty() || s.front() == '#') continue;
    std::vector<absl::string_view> tokens = absl::StrSplit(s, absl::ByAnyChar(" \t,"), absl::SkipEmpty());
    const int count = static_cast<int>(tokens.size());
    if (count != 3 && count != 6) {
      return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' line ", line_no, ": expected 3 (x y z) or ",
                                                     "6 (x y z r g b) values, got ", count));
    }
    if (values_per_line == 0) values_per_line = count;
    if (count != values_per_line) {
      return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' line ", line_no, ": ", count,
                                                     " values but earlier lines have ", values_per_line));
    }
    double v[6];
    for (int i = 0; i < count; ++i) {
      if (!absl::SimpleAtod(tokens[i], &v[i])) {
        return absl::InvalidArgumentError(
            absl::StrCat("cloud file '", path, "' line ", line_no, ": '", tokens[i], "' is not a number"));
      }
    }
    cloud.points.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (count == 6) {
      std::array<std::uint8_t, 3> rgb;
      for (int i = 0; i < 3; ++i) {
        if (!(v[3 + i] >= 0.0 && v[3 + i] <= 255.0)) {
          return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' line ", line_no,
                                                         ": colour value ", v[3 + i], " is outside [0, 255]"));
        }
        rgb[i] = static_cast<std::uint8_t>(std::lround(v[3 + i]));
      }
      cloud.rgb.push_back(rgb);
    }
  }
  if (in.bad()) return absl::InternalError(absl::StrCat("read error on cloud file '", path, "'"));
  return cloud;
}

absl::Status WriteXyz(const std::string& path, const PointCloud& cloud) {
  std::ofstream out(path);
  if (!out) return absl::InternalError(absl::StrCat("cannot open '", path, "' for writing"));
  out.precision(9);
  const bool rgb = cloud.has_rgb();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    out << p.x() << ' ' << p.y() << ' ' << p.z();
    if (rgb) out << ' ' << int{cloud.rgb[i][0]} << ' ' << int{cloud.rgb[i][1]} << ' ' << int{cloud.rgb[i][2]};
    out << '\n';
  }
  out.flush();
  if (!out) return absl::InternalError(absl::StrCat("write error on '", path, "'"));
  return absl::OkStatus();
}

/// PLY has no standard viewpoint, and PCL 1.13's PLYReader does not return the camera element
/// its own writer emits, so PLY files are written here (binary little endian) with the viewpoint
/// in a header comment "comment graspd_viewpoint x y z", which ReadCloudFile reads back.
constexpr char kPlyViewpointComment[] = "comment graspd_viewpoint";

absl::Status WritePly(const std::string& path, const PointCloud& cloud) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return absl::InternalError(absl::StrCat("cannot open '", path, "' for writing"));
  const bool rgb = cloud.has_rgb(), normals = cloud.has_normals();
  out << "ply\nformat binary_little_endian 1.0\ncomment written by graspd\n";
  {
    std::ostringstream vp;
    vp.precision(9);
    vp << kPlyViewpointComment << ' ' << cloud.viewpoint.x() << ' ' << cloud.viewpoint.y() << ' '
       << cloud.viewpoint.z() << '\n';
    out << vp.str();
  }
  out << "element vertex " << cloud.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (rgb) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  out << "end_header\n";
  static_assert(sizeof(float) == 4, "PLY float is 4 bytes");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    // x86/ARM little endian: the in-memory float bytes are the file's bytes.
    out.write(reinterpret_cast<const char*>(cloud.points[i].data()), 12);
    if (rgb) out.write(reinterpret_cast<const char*>(cloud.rgb[i].data()), 3);
    if (normals) out.write(reinterpret_cast<const char*>(cloud.normals[i].data()), 12);
  }
  out.flush();
  if (!out) return absl::InternalError(absl::StrCat("write error on '", path, "'"));
  return absl::OkStatus();
}

/// The viewpoint from a graspd PLY header comment, if present.
std::optional<Eigen::Vector3f> PlyViewpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  for (int n = 0; n < 200 && std::getline(in, line); ++n) {
    if (line.rfind("end_header", 0) == 0) break;
    if (line.rfind(kPlyViewpointComment, 0) != 0) continue;
    std::vector<std::string> tok = absl::StrSplit(line.substr(sizeof(kPlyViewpointComment) - 1), ' ', absl::SkipEmpty());
    Eigen::Vector3f v;
    if (tok.size() == 3 && absl::SimpleAtof(tok[0], &v.x()) && absl::SimpleAtof(tok[1], &v.y()) &&
        absl::SimpleAtof(tok[2], &v.z()) && v.allFinite()) {
      return v;
    }
  }
  return std::nullopt;
}

/// PointCloud -> PCLPointCloud2 with a packed layout: x y z [rgb] [normal_x normal_y normal_z],
/// all 4-byte. (Not via pcl::toPCLPointCloud2 of PointXYZRGBNormal: its fields are not in offset
/// order, and PCL 1.13's PCD writer then emits a negative padding COUNT that its own reader
/// cannot parse.) rgb is PCL's packed 0x00RRGGBB stored in a FLOAT32 field.
pcl::PCLPointCloud2 ToBlob(const PointCloud& cloud) {
  pcl::PCLPointCloud2 blob;
  std::vector<std::string> names{"x", "y", "z"};
  if (cloud.has_rgb()) names.push_back("rgb");
  if (cloud.has_normals()) names.insert(names.end(), {"normal_x", "normal_y", "normal_z"});
  for (std::size_t i = 0; i < names.size(); ++i) {
    pcl::PCLPointField f;
    f.name = names[i];
    f.offset = static_cast<std::uint32_t>(4 * i);
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    blob.fields.push_back(f);
  }
  blob.height = 1;
  blob.width = static_cast<std::uint32_t>(cloud.size());
  blob.point_step = static_cast<std::uint32_t>(4 * names.size());
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = false;
  blob.is_bigendian = false;
  blob.data.resize(static_cast<std::size_t>(blob.row_step));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint8_t* p = blob.data.data() + i * blob.point_step;
    std::memcpy(p, cloud.points[i].data(), 12);
    std::size_t off = 12;
    if (cloud.has_rgb()) {
      const std::uint32_t packed = (std::uint32_t{cloud.rgb[i][0]} << 16) | (std::uint32_t{cloud.rgb[i][1]} << 8) |
                                   std::uint32_t{cloud.rgb[i][2]};
      std::memcpy(p + off, &packed, 4);
      off += 4;
    }
    if (cloud.has_normals()) std::memcpy(p + off, cloud.normals[i].data(), 12);
  }
  return blob;
}

/// PCL 1.13 mishandles some malformed PCD headers (it loops forever on a negative COUNT and
/// dereferences missing fields), so the header lines are checked here first: FIELDS, SIZE,
/// TYPE and COUNT must agree in length, with sizes in {1,2,4,8}, types in {I,U,F} and counts >= 1.
absl::Status CheckPcdHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open cloud file '", path, "'"));
  std::string line;
  std::vector<std::string> fields, sizes, types, counts;
  bool data = false;
  for (int n = 0; n < 64 && std::getline(in, line); ++n) {
    std::vector<std::string> tok = absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string key = tok[0];
    tok.erase(tok.begin());
    if (key == "FIELDS") fields = tok;
    else if (key == "SIZE") sizes = tok;
    else if (key == "TYPE") types = tok;
    else if (key == "COUNT") counts = tok;
    else if (key == "DATA") { data = true; break; }
  }
  auto bad = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' has an invalid PCD header: ", why));
  };
  if (!data) return bad("no DATA line");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size())) {
    return bad(absl::StrCat(fields.size(), " FIELDS, ", sizes.size(), " SIZE, ", types.size(), " TYPE, ",
                            counts.size(), " COUNT entries"));
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (sizes[i] != "1" && sizes[i] != "2" && sizes[i] != "4" && sizes[i] != "8") {
      return bad(absl::StrCat("SIZE of '", fields[i], "' is ", sizes[i]));
    }
    if (types[i] != "I" && types[i] != "U" && types[i] != "F") return bad(absl::StrCat("TYPE of '", fields[i], "' is ", types[i]));
    int count = 1;
    if (!counts.empty() && (!absl::SimpleAtoi(counts[i], &count) || count < 1)) {
      return bad(absl::StrCat("COUNT of '", fields[i], "' is ", counts[i]));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PointCloud> ReadCloudFile(const std::string& path) {
  const Format format = FormatOf(path);
  if (format == Format::kUnknown) return UnknownFormat(path);
  if (!FileExists(path)) return absl::NotFoundError(absl::StrCat("cloud file '", path, "' does not exist"));
  if (format == Format::kXyz) return ReadXyz(path);
  // PCL reports problems by return code (and may throw pcl::PCLException on corrupt input).
  try {
    pcl::PCLPointCloud2 blob;
    Eigen::Vector4f origin = Eigen::Vector4f::Zero();
    Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
    int version = 0;
    int rc;
    if (format == Format::kPcd) {
      pcl::PCDReader reader;
      if (auto st = CheckPcdHeader(path); !st.ok()) return st;
      int data_type = 0;
      unsigned int data_idx = 0;
      rc = reader.readHeader(path, blob, origin, orientation, version, data_type, data_idx);
      if (rc < 0 || blob.fields.empty() || blob.point_step == 0) {
        return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' has no valid PCD header"));
      }
      if (static_cast<std::size_t>(blob.width) * blob.height == 0) return FromBlob(path, blob, origin);
      rc = reader.read(path, blob, origin, orientation, version);
    } else {
      pcl::PLYReader reader;
      rc = reader.read(path, blob, origin, orientation, version);
    }
    if (rc < 0) {
      return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' could not be parsed (PCL error ", rc, ")"));
    }
    auto cloud = FromBlob(path, blob, origin);
    if (cloud.ok() && format == Format::kPly) {
      if (auto v = PlyViewpoint(path)) cloud->viewpoint = *v;
    }
    return cloud;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cloud file '", path, "' could not be parsed: ", e.what()));
  }
}

absl::Status WriteCloudFile(const std::string& path, const PointCloud& cloud) {
  const Format format = FormatOf(path);
  if (format == Format::kUnknown) return UnknownFormat(path);
  if ((!cloud.normals.empty() && !cloud.has_normals()) || (!cloud.rgb.empty() && !cloud.has_rgb())) {
    return absl::InvalidArgumentError(absl::StrCat("cloud has ", cloud.size(), " points, ", cloud.normals.size(),
                                                   " normals and ", cloud.rgb.size(), " colours"));
  }
  if (format == Format::kXyz) return WriteXyz(path, cloud);
  if (format == Format::kPly) return WritePly(path, cloud);
  try {
    const pcl::PCLPointCloud2 blob = ToBlob(cloud);
    const Eigen::Vector4f origin(cloud.viewpoint.x(), cloud.viewpoint.y(), cloud.viewpoint.z(), 0.0f);
    const Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
    int rc;
    pcl::PCDWriter writer;
    rc = writer.writeBinary(path, blob, origin, orientation);
    if (rc < 0) return absl::InternalError(absl::StrCat("writing cloud file '", path, "' failed (PCL error ", rc, ")"));
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("writing cloud file '", path, "' failed: ", e.what()));
  }
}

}  // namespace grasp
