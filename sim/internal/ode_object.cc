#include "sim/internal/ode_object.h"

namespace graspd::sim::internal {

OdeObjectGeometry::OdeObjectGeometry(const PreparedObject& object) : object_(object) {
  const bool mesh = object.type == ShapeType::kMesh;
  if (mesh) {
    vertices_.reserve(3 * object.vertices_B.size());
    for (const auto& v : object.vertices_B) vertices_.insert(vertices_.end(), {v.x(), v.y(), v.z()});
  }
  if (mesh) {
    indices_.reserve(3 * object.triangles.size());
    for (const auto& t : object.triangles) {
      indices_.insert(indices_.end(), {static_cast<dTriIndex>(t[0]), static_cast<dTriIndex>(t[1]),
                                       static_cast<dTriIndex>(t[2])});
    }
    trimesh_data_ = dGeomTriMeshDataCreate();
    // Packed xyz doubles: stride 3 * sizeof(double) (dGeomTriMeshDataBuildSimple would expect 4).
    dGeomTriMeshDataBuildDouble(trimesh_data_, vertices_.data(), 3 * sizeof(double),
                                static_cast<int>(object.vertices_B.size()), indices_.data(),
                                static_cast<int>(indices_.size()), 3 * sizeof(dTriIndex));
    dGeomTriMeshDataPreprocess2(trimesh_data_,
                                (1U << dTRIDATAPREPROCESS_BUILD_CONCAVE_EDGES) |
                                    (1U << dTRIDATAPREPROCESS_BUILD_FACE_ANGLES),
                                nullptr);
  }
  for (const ConvexPiece& piece : object.convex_pieces) {
    ConvexArrays c;
    c.p_BP = piece.p_BP;
    for (const auto& v : piece.vertices_P) c.points.insert(c.points.end(), {v.x(), v.y(), v.z()});
    for (const auto& p : piece.planes_P) c.planes.insert(c.planes.end(), {p.x(), p.y(), p.z(), p.w()});
    for (const auto& t : piece.triangles) c.polygons.insert(c.polygons.end(), {3u, t[0], t[1], t[2]});
    convex_.push_back(std::move(c));
  }
}

dGeomID OdeObjectGeometry::CreateConvex(dSpaceID space, const ConvexArrays& c) const {
  return dCreateConvex(space, c.planes.data(), static_cast<unsigned>(c.planes.size() / 4), c.points.data(),
                       static_cast<unsigned>(c.points.size() / 3), c.polygons.data());
}

OdeObjectGeometry::~OdeObjectGeometry() {
  if (trimesh_data_ != nullptr) dGeomTriMeshDataDestroy(trimesh_data_);
}

namespace {
void Tag(dGeomID g, dBodyID body) {
  dGeomSetBody(g, body);
  dGeomSetData(g, reinterpret_cast<void*>(kRoleObject));
  dGeomSetCategoryBits(g, kObjectCategory);
  dGeomSetCollideBits(g, kGripperCategory);
}
}  // namespace

dGeomID OdeObjectGeometry::CreateGeoms(dSpaceID space, dBodyID body) const {
  const PreparedObject& o = object_;
  dGeomID g = nullptr;
  switch (o.type) {
    case ShapeType::kPrimitive: {
      const Primitive& p = o.primitive;
      switch (p.type) {
        case PrimitiveType::kBox: g = dCreateBox(space, p.box_size.x(), p.box_size.y(), p.box_size.z()); break;
        case PrimitiveType::kCylinder: g = dCreateCylinder(space, p.radius_m, p.length_m); break;
        case PrimitiveType::kSphere: g = dCreateSphere(space, p.radius_m); break;
        case PrimitiveType::kCapsule: g = dCreateCapsule(space, p.radius_m, p.length_m); break;
      }
      Tag(g, body);
      return g;
    }
    case ShapeType::kMesh:
      g = dCreateTriMesh(space, trimesh_data_, nullptr, nullptr, nullptr);
      Tag(g, body);
      return g;
    case ShapeType::kCloud:
      if (convex_.size() == 1) {
        g = CreateConvex(space, convex_.front());
        Tag(g, body);
        dGeomSetOffsetPosition(g, convex_.front().p_BP.x(), convex_.front().p_BP.y(), convex_.front().p_BP.z());
        return g;
      } else if (!convex_.empty()) {
        // Several pieces: a nested simple space, like the voxel spheres below; each piece's geom
        // sits at its offset p_BP in the body frame.
        dSpaceID nested = dSimpleSpaceCreate(space);
        dSpaceSetCleanup(nested, 1);
        for (const ConvexArrays& c : convex_) {
          dGeomID piece = CreateConvex(nested, c);
          Tag(piece, body);
          dGeomSetOffsetPosition(piece, c.p_BP.x(), c.p_BP.y(), c.p_BP.z());
        }
        dGeomID ng = reinterpret_cast<dGeomID>(nested);
        dGeomSetCategoryBits(ng, kObjectCategory);
        dGeomSetCollideBits(ng, kGripperCategory);
        return ng;
      } else {
        // A nested simple space: the top-level broadphase sees one AABB, not hundreds of spheres
        // (a flat hash space with ~700 spheres was ~20x slower, ode-shake-test.md).
        dSpaceID nested = dSimpleSpaceCreate(space);
        dSpaceSetCleanup(nested, 1);
        for (const auto& c : o.sphere_centers_B) {
          dGeomID s = dCreateSphere(nested, o.sphere_radius_m);
          Tag(s, body);
          dGeomSetOffsetPosition(s, c.x(), c.y(), c.z());
        }
        dGeomID ng = reinterpret_cast<dGeomID>(nested);
        dGeomSetCategoryBits(ng, kObjectCategory);
        dGeomSetCollideBits(ng, kGripperCategory);
        return ng;
      }
  }
  return g;
}

void OdeObjectGeometry::DestroyGeoms(dGeomID top) {
  if (top == nullptr) return;
  if (dGeomIsSpace(top)) {
    dSpaceDestroy(reinterpret_cast<dSpaceID>(top));  // cleanup mode destroys the spheres
  } else {
    dGeomDestroy(top);
  }
}

dBodyID CreateObjectBody(dWorldID world, const PreparedObject& object, const Eigen::Isometry3d& X_CB,
                         double mass_scale) {
  dBodyID body = dBodyCreate(world);
  const Eigen::Matrix3d I = object.mass.inertia * mass_scale;
  dMass m;
  dMassSetZero(&m);
  // Centre of mass at the body origin (dBodySetMass rejects anything else).
  dMassSetParameters(&m, object.mass.mass_kg * mass_scale, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2),
                     I(1, 2));
  dBodySetMass(body, &m);
  SetBodyPose(body, X_CB);
  return body;
}

Eigen::Isometry3d BodyPose(dBodyID body) {
  const dReal* p = dBodyGetPosition(body);
  const dReal* R = dBodyGetRotation(body);  // row-major 3x4
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = R[4 * i + j];
    X.translation()[i] = p[i];
  }
  return X;
}

void SetBodyPose(dBodyID body, const Eigen::Isometry3d& X) {
  dBodySetPosition(body, X.translation().x(), X.translation().y(), X.translation().z());
  dMatrix3 R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[4 * i + j] = X.linear()(i, j);
    R[4 * i + 3] = 0.0;
  }
  dBodySetRotation(body, R);
}

}  // namespace graspd::sim::internal
