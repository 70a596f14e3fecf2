// DeviceBackend's triangle meshes and posed (moving or turned) colliders (docs/meshes.md,
// kernels/common/dr_posed.h): the trees are the cpu backend's, built on the host once
// (cpu_reference/triangle_bvh.cpp: median splits, depth first, leaves of 4) and uploaded
// flat; a moving mesh is rigid, so its tree is over its triangles in the body frame and
// never refit. The poses come from the same keyframe interpolation as on the cpu
// (cpu_reference/posed_colliders.cpp), written for each step before the collide kernel.
#include <string>

#include "backends/device/device_backend.hpp"
#include "drape/error.hpp"

namespace drape::device {

using K = KernelId;

namespace {

constexpr int kStackEntries = 64;  // DR_BVH_STACK (kernels/common/dr_mesh.h)
constexpr int kPosedStride = 14;   // DR_POSED_STRIDE (kernels/common/dr_posed.h)

void append_frame(std::vector<double>& out, const reference::BodyFrame& f) {
  out.insert(out.end(), {f.centre[0], f.centre[1], f.centre[2], 0.0});
  for (int r = 0; r < 3; ++r) out.insert(out.end(), {f.rotation(r, 0), f.rotation(r, 1), f.rotation(r, 2), 0.0});
  out.insert(out.end(), {f.velocity[0], f.velocity[1], f.velocity[2], 0.0});
  out.insert(out.end(), {f.angular_velocity[0], f.angular_velocity[1], f.angular_velocity[2], 0.0});
}

}  // namespace

// Takes the posed colliders out of desc (as the cpu backend does: what is left is static
// and axis-aligned, and keeps dr_resolve_colliders' path) and uploads every mesh's tree:
// the static meshes first (device mesh 0 .. n_static_meshes_ - 1), then the posed ones in
// the posed colliders' order.
void DeviceBackend::init_meshes(SystemDesc& desc) {
  posed_.build(desc.spheres, desc.boxes, desc.meshes);
  const std::vector<reference::MeshObstacle> statics = reference::build_mesh_obstacles(desc.meshes);
  std::vector<const reference::MeshObstacle*> all;
  for (const auto& o : statics) all.push_back(&o);
  posed_mesh_index_.assign(posed_.size(), -1);
  for (std::size_t i = 0; i < posed_.size(); ++i)
    if (posed_[i].shape == reference::PosedCollider::Shape::Mesh) {
      posed_mesh_index_[i] = static_cast<int>(all.size());
      all.push_back(posed_[i].mesh);
    }
  n_static_meshes_ = static_cast<int>(statics.size());
  n_posed_ = static_cast<int>(posed_.size());
  ext_colliders_ = !all.empty() || n_posed_ > 0;
  if (!ext_colliders_) return;
  std::vector<std::int32_t> info, links, ids;
  std::vector<double> coef, nodes, corners;
  std::int64_t node0 = 0, tri0 = 0;
  for (const reference::MeshObstacle* o : all) {
    const reference::TriangleBvh& b = o->bvh;
    if (b.depth + 2 > kStackEntries)
      throw Error(ExitCode::Failure, api_ + ": a mesh's tree is deeper than the device walk's stack");
    const std::int64_t nn = b.node_total(), nt = static_cast<std::int64_t>(b.triangle_id.size());
    if (node0 + nn > INT32_MAX / 2 || tri0 + nt > INT32_MAX / 3)
      throw Error(ExitCode::Failure, api_ + ": too many mesh triangles for 32-bit device indices");
    info.insert(info.end(), {static_cast<std::int32_t>(node0), static_cast<std::int32_t>(tri0),
                             static_cast<std::int32_t>(nn), static_cast<std::int32_t>(nt)});
    coef.insert(coef.end(), {o->mesh->restitution, o->mesh->friction, o->mesh->thickness, 0.0});
    for (std::int64_t k = 0; k < nn; ++k) {
      const double* bb = b.node_bounds.data() + 6 * k;
      nodes.insert(nodes.end(), {bb[0], bb[1], bb[2], 0.0, bb[3], bb[4], bb[5], 0.0});
      links.push_back(b.node_first[static_cast<std::size_t>(k)]);
      links.push_back(b.node_count[static_cast<std::size_t>(k)]);
    }
    for (std::int64_t t = 0; t < nt; ++t) {
      for (int c = 0; c < 3; ++c) {
        const double* x = b.corners.data() + 9 * t + 3 * c;
        corners.insert(corners.end(), {x[0], x[1], x[2], 0.0});
      }
      ids.push_back(b.triangle_id[static_cast<std::size_t>(t)]);
    }
    node0 += nn;
    tri0 += nt;
  }
  n_meshes_ = static_cast<int>(all.size());
  mesh_info_ = buffer_of(info.data(), info.size() * sizeof(std::int32_t), "mesh table");
  mesh_coef_ = reals_of(coef, "mesh coefficients");
  mesh_nodes_ = reals_of(nodes, "mesh tree nodes");
  mesh_links_ = buffer_of(links.data(), links.size() * sizeof(std::int32_t), "mesh tree links");
  mesh_corners_ = reals_of(corners, "mesh triangles");
  mesh_tri_id_ = buffer_of(ids.data(), ids.size() * sizeof(std::int32_t), "mesh triangle ids");
}

// The posed colliders' records for the step [collider_time_, collider_time_ + dt],
// staged for the kernel queued next (null without posed colliders).
void* DeviceBackend::stage_posed(double dt) {
  if (n_posed_ == 0) return nullptr;
  posed_.prepare(collider_time_, collider_time_ + dt);
  std::vector<double> rec;
  rec.reserve(static_cast<std::size_t>(4 * kPosedStride * n_posed_));
  using Shape = reference::PosedCollider::Shape;
  for (std::size_t i = 0; i < posed_.size(); ++i) {
    const reference::PosedCollider& c = posed_[i];
    const double shape = c.shape == Shape::Sphere ? 0.0 : c.shape == Shape::Box ? 1.0 : 2.0;
    rec.insert(rec.end(), {shape, c.restitution, c.friction, static_cast<double>(posed_mesh_index_[i])});
    if (c.shape == Shape::Box)
      rec.insert(rec.end(), {c.box.half_extents[0], c.box.half_extents[1], c.box.half_extents[2], 0.0});
    else
      rec.insert(rec.end(), {c.sphere.radius, 0.0, 0.0, 0.0});
    append_frame(rec, posed_.start(i));
    append_frame(rec, posed_.end(i));
  }
  posed_bytes_ = devpack::to_device_reals(rec, dbl_);
  return ctx_->stage(posed_bytes_.data(), posed_bytes_.size(), "posed colliders");
}

void DeviceBackend::collide_posed(const DeviceArray& before, DeviceArray& after, double dt) {
  void* posed = stage_posed(dt);
  launch(K::dr_collide_posed, n_, n_, before.buf, after.buf, radius_, RealArg{dt}, planes_,
         static_cast<std::int32_t>(n_planes_), spheres_, static_cast<std::int32_t>(n_spheres_), boxes_,
         static_cast<std::int32_t>(n_boxes_), posed ? posed : dummy_.get(), static_cast<std::int32_t>(n_posed_),
         or_dummy(mesh_info_), static_cast<std::int32_t>(n_static_meshes_), or_dummy(mesh_coef_),
         or_dummy(mesh_nodes_), or_dummy(mesh_links_), or_dummy(mesh_corners_), or_dummy(mesh_tri_id_));
}

std::vector<MeshQueryHit> DeviceBackend::mesh_query(int mesh, const std::vector<Vec3>& points, double radius,
                                                    bool segments) {
  if (mesh < 0 || mesh >= n_meshes_) throw Error(ExitCode::Failure, api_ + ": mesh_query: no mesh " + std::to_string(mesh));
  const std::size_t per = segments ? 2 : 1;
  const std::int64_t count = static_cast<std::int64_t>(points.size() / per);
  std::vector<MeshQueryHit> out(static_cast<std::size_t>(count));
  if (count == 0) return out;
  std::vector<double> in;
  in.reserve(4 * points.size());
  for (const Vec3& p : points) in.insert(in.end(), {p[0], p[1], p[2], 0.0});
  Buffer src = reals_of(in, "mesh query points");
  Buffer dst = buffer(static_cast<std::size_t>(count) * 4 * real_size_, "mesh query results");
  launch(segments ? K::dr_mesh_contact_query : K::dr_mesh_nearest_query, count, count, src, dst, RealArg{radius},
         static_cast<std::int32_t>(mesh), or_dummy(mesh_info_), or_dummy(mesh_nodes_), or_dummy(mesh_links_),
         or_dummy(mesh_corners_), or_dummy(mesh_tri_id_));
  std::vector<unsigned char> bytes(static_cast<std::size_t>(count) * 4 * real_size_);
  ctx_->read(bytes.data(), dst.get(), bytes.size(), "mesh query results");
  std::vector<Real4> r;
  devpack::from_device_reals(bytes, dbl_, r);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = {static_cast<std::int32_t>(r[k][0]), r[k][1]};
  return out;
}

}  // namespace drape::device
