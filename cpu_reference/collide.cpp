#include "cpu_reference/collide.hpp"

#include <cmath>
#include <limits>

namespace drape::reference {
namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

template <typename Real>
V3<Real> to_v3(const Vec3& v) { return V3<Real>(Real(v[0]), Real(v[1]), Real(v[2])); }

// The earliest contact of the segment x0 -> x1 with one collider.
template <typename Real>
struct Impact {
  Real s = Real(2);  // fraction of the segment; > 1: none
  V3<Real> point;    // centre of the particle at contact (on the inflated surface)
  V3<Real> normal;   // outward unit normal there
  Real restitution = 0, friction = 0;
  bool mesh = false;  // the contact is a mesh's (resting contacts are resolved, below)
  // A posed collider's contact (posed_colliders.hpp): its index, the surface's velocity
  // at the contact, the time of the contact and the contact point and normal in the body
  // frame (for the resting slide).
  int posed = -1;
  V3<Real> surface_velocity = V3<Real>::Zero();
  double time = 0.0;
  Eigen::Vector3d body_point = Eigen::Vector3d::Zero(), body_normal = Eigen::Vector3d::UnitY();
};

template <typename Real>
void plane_impact(const Plane& pl, const V3<Real>& x0, const V3<Real>& x1, Real r, Impact<Real>& best) {
  const V3<Real> n = to_v3<Real>(pl.normal), p = to_v3<Real>(pl.point);
  const Real d0 = (x0 - p).dot(n) - r;
  const Real d1 = (x1 - p).dot(n) - r;
  if (d1 >= 0) return;  // ends outside: no crossing (a straight segment cannot dip in and out)
  // Started inside (initial overlap, or rounding after a previous impact): contact at s = 0.
  const Real s = d0 > 0 ? d0 / (d0 - d1) : Real(0);
  if (s >= best.s) return;
  best.s = s;
  best.point = x0 + s * (x1 - x0);
  best.point -= ((best.point - p).dot(n) - r) * n;  // exactly on the surface
  best.normal = n;
  best.restitution = Real(pl.restitution);
  best.friction = Real(pl.friction);
}

template <typename Real>
void sphere_impact(const Sphere& sp, const V3<Real>& x0, const V3<Real>& x1, Real r, Impact<Real>& best) {
  const V3<Real> c = to_v3<Real>(sp.center);
  const Real big_r = Real(sp.radius) + r;
  const V3<Real> d = x1 - x0, m = x0 - c;
  const Real f0 = m.squaredNorm() - big_r * big_r;
  Real s;
  if (f0 <= 0) {
    if ((x1 - c).squaredNorm() >= big_r * big_r && f0 == 0) return;  // touching, leaving
    s = 0;  // started inside
  } else {
    // |m + s d|^2 = R^2  ->  a s^2 + 2 b s + f0 = 0, entering root.
    const Real a = d.squaredNorm();
    const Real b = m.dot(d);
    if (a <= 0 || b >= 0) return;  // not moving, or moving away
    const Real disc = b * b - a * f0;
    if (disc < 0) return;
    s = f0 / (-b + std::sqrt(disc));  // the smaller root, in a form without cancellation
    if (s > 1) return;
  }
  if (s >= best.s) return;
  const V3<Real> at = x0 + s * d;
  V3<Real> n = at - c;
  const Real len = n.norm();
  n = len > 0 ? V3<Real>(n / len) : V3<Real>(0, 1, 0);
  best.s = s;
  best.point = c + big_r * n;
  best.normal = n;
  best.restitution = Real(sp.restitution);
  best.friction = Real(sp.friction);
}

// The box inflated by r: [lo, hi] per axis.
template <typename Real>
void inflated_box(const Box& bx, Real r, V3<Real>& lo, V3<Real>& hi) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = Real(bx.center[k]) - Real(bx.half_extents[k]) - r;
    hi[k] = Real(bx.center[k]) + Real(bx.half_extents[k]) + r;
  }
}

// The face of the inflated box nearest to a point inside it: axis and side (+1 / -1).
template <typename Real>
void nearest_face(const V3<Real>& x, const V3<Real>& lo, const V3<Real>& hi, int& axis, Real& side) {
  Real best = std::numeric_limits<Real>::infinity();
  axis = 1;
  side = Real(1);
  for (int k = 0; k < 3; ++k) {
    if (hi[k] - x[k] < best) { best = hi[k] - x[k]; axis = k; side = Real(1); }
    if (x[k] - lo[k] < best) { best = x[k] - lo[k]; axis = k; side = Real(-1); }
  }
}

template <typename Real>
bool strictly_inside(const V3<Real>& x, const V3<Real>& lo, const V3<Real>& hi) {
  for (int k = 0; k < 3; ++k)
    if (!(x[k] > lo[k] && x[k] < hi[k])) return false;
  return true;
}

// Segment against the inflated box by slabs: the entering face is the last slab entered.
// A segment may pass through a box within one step, so both ends outside is no proof of
// a miss (unlike a plane).
template <typename Real>
void box_impact(const Box& bx, const V3<Real>& x0, const V3<Real>& x1, Real r, Impact<Real>& best) {
  V3<Real> lo, hi;
  inflated_box(bx, r, lo, hi);
  V3<Real> n = V3<Real>::Zero();
  Real s;
  V3<Real> point;
  if (strictly_inside(x0, lo, hi)) {  // started inside: contact at s = 0 on the nearest face
    int axis;
    Real side;
    nearest_face(x0, lo, hi, axis, side);
    s = 0;
    point = x0;
    point[axis] = side > 0 ? hi[axis] : lo[axis];
    n[axis] = side;
  } else {
    const V3<Real> d = x1 - x0;
    Real enter = -std::numeric_limits<Real>::infinity(), exit = std::numeric_limits<Real>::infinity();
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) {
        if (!(x0[k] > lo[k] && x0[k] < hi[k])) return;  // parallel to this slab, outside it
        continue;
      }
      Real t_near = ((d[k] > 0 ? lo[k] : hi[k]) - x0[k]) / d[k];
      Real t_far = ((d[k] > 0 ? hi[k] : lo[k]) - x0[k]) / d[k];
      if (t_near > enter) { enter = t_near; axis = k; }
      exit = std::min(exit, t_far);
    }
    if (axis < 0 || enter > exit || enter > 1 || !(exit > 0)) return;
    s = std::max(Real(0), enter);
    point = x0 + s * d;
    point[axis] = d[axis] > 0 ? lo[axis] : hi[axis];
    n[axis] = d[axis] > 0 ? Real(-1) : Real(1);
  }
  if (s >= best.s) return;
  best.s = s;
  best.point = point;
  best.normal = n;
  best.restitution = Real(bx.restitution);
  best.friction = Real(bx.friction);
}

template <typename Real>
void mesh_impact(const std::vector<MeshObstacle>& meshes, const V3<Real>& x0, const V3<Real>& x1, Real r,
                 Impact<Real>& best) {
  const MeshContact hit = first_mesh_contact(meshes, x0.template cast<double>(), x1.template cast<double>(), double(r));
  if (!(hit.s < double(best.s))) return;
  best.s = Real(hit.s);
  best.point = hit.point.cast<Real>();
  best.normal = hit.normal.cast<Real>();
  best.restitution = Real(hit.restitution);
  best.friction = Real(hit.friction);
  best.mesh = true;
}

// A posed collider's frame at time ta, the start of the current pass (the step's start
// frame unless an impact has advanced it).
inline BodyFrame frame_at(const PosedColliders& posed, std::size_t i, double ta) {
  return ta == posed.t0() ? posed.start(i) : posed[i].frame(ta);
}

// The segment x0 (time ta) -> x1 (the step's end) against posed collider i: both ends
// mapped into its body frame, swept there against the fixed shape (exact for a body that
// only translates within the step), the contact mapped back with the pose at its time.
template <typename Real>
void posed_impact(const PosedColliders& posed, std::size_t i, double ta, const V3<Real>& x0, const V3<Real>& x1,
                  Real r, Impact<Real>& best) {
  const PosedCollider& c = posed[i];
  const Eigen::Vector3d y0 = frame_at(posed, i, ta).to_body(x0.template cast<double>());
  const Eigen::Vector3d y1 = posed.end(i).to_body(x1.template cast<double>());
  Impact<double> local;
  switch (c.shape) {
    case PosedCollider::Shape::Sphere: sphere_impact<double>(c.sphere, y0, y1, double(r), local); break;
    case PosedCollider::Shape::Box: box_impact<double>(c.box, y0, y1, double(r), local); break;
    case PosedCollider::Shape::Mesh: {
      const MeshContact m = first_mesh_contact(*c.mesh, y0, y1, double(r));
      if (m.s < local.s) {
        local.s = m.s;
        local.point = m.point;
        local.normal = m.normal;
      }
      break;
    }
  }
  if (!(local.s <= 1) || !(Real(local.s) < best.s)) return;
  const double tc = ta + local.s * (posed.t1() - ta);
  const BodyFrame fc = c.frame(tc);
  const Eigen::Vector3d p = fc.to_world(local.point);
  best.s = Real(local.s);
  best.point = p.cast<Real>();
  best.normal = (fc.rotation * local.normal).cast<Real>();
  best.restitution = Real(c.restitution);
  best.friction = Real(c.friction);
  best.mesh = false;
  best.posed = static_cast<int>(i);
  best.surface_velocity = fc.surface_velocity(p).cast<Real>();
  best.time = tc;
  best.body_point = local.point;
  best.body_normal = local.normal;
}

// Removes the inward normal part of v and shortens the tangential part by Coulomb
// friction mu times the impulse per mass that took, never reversing it.
template <typename Real>
V3<Real> stop_inward(const V3<Real>& v, const V3<Real>& n, Real mu) {
  const Real vn = v.dot(n);
  if (vn >= 0) return v;
  V3<Real> vt = v - vn * n;
  const Real vt_len = vt.norm();
  if (vt_len > 0) vt *= std::max(Real(0), Real(1) + mu * vn / vt_len);
  return vt;
}

// Reflects the velocity at impact: normal part scaled by -e, tangential part shortened by
// Coulomb friction mu * (normal impulse per mass), never reversed.
template <typename Real>
V3<Real> reflect(const V3<Real>& v, const Impact<Real>& hit) {
  const Real vn = v.dot(hit.normal);
  if (vn >= 0) return v;  // already separating
  V3<Real> vt = v - vn * hit.normal;
  const Real vt_len = vt.norm();
  const Real dvn = -(Real(1) + hit.restitution) * vn;
  if (vt_len > 0) vt *= std::max(Real(0), Real(1) - hit.friction * dvn / vt_len);
  return vt - hit.restitution * vn * hit.normal;
}

// Still inside a posed sphere or box at the step's end (as for the static ones): onto its
// surface, the inward velocity relative to the surface dropped. Meshes are shells with
// no inside; the sweep holds them.
template <typename Real>
void project_out_of_posed(const PosedColliders& posed, Real r, V3<Real>& x1, V3<Real>& v1) {
  for (std::size_t i = 0; i < posed.size(); ++i) {
    const PosedCollider& c = posed[i];
    if (c.shape == PosedCollider::Shape::Mesh) continue;
    const BodyFrame& f1 = posed.end(i);
    Eigen::Vector3d y = f1.to_body(x1.template cast<double>());
    Eigen::Vector3d n_body = Eigen::Vector3d::Zero();
    if (c.shape == PosedCollider::Shape::Sphere) {
      const double big_r = c.sphere.radius + double(r);
      const double len = y.norm();
      if (!(len < big_r)) continue;
      n_body = len > 0 ? Eigen::Vector3d(y / len) : Eigen::Vector3d::UnitY();
      y = big_r * n_body;
    } else {
      V3<double> lo, hi;
      inflated_box(c.box, double(r), lo, hi);
      if (!strictly_inside(y, lo, hi)) continue;
      int axis;
      double side;
      nearest_face(y, lo, hi, axis, side);
      y[axis] = side > 0 ? hi[axis] : lo[axis];
      n_body[axis] = side;
    }
    const Eigen::Vector3d x = f1.to_world(y);
    const V3<Real> n = (f1.rotation * n_body).template cast<Real>();
    const V3<Real> vs = f1.surface_velocity(x).template cast<Real>();
    x1 = x.template cast<Real>();
    const Real vn = (v1 - vs).dot(n);
    if (vn < 0) v1 -= vn * n;
  }
}

}  // namespace

template <typename Real>
void resolve_collider_impacts(ParticleMotion<Real>& mo, Real r, Real dt, const std::vector<Plane>& planes,
                              const std::vector<Sphere>& spheres, const std::vector<Box>& boxes,
                              const std::vector<MeshObstacle>& meshes, const PosedColliders* posed_set) {
  const PosedColliders* posed = posed_set && !posed_set->empty() ? posed_set : nullptr;
  if (planes.empty() && spheres.empty() && boxes.empty() && meshes.empty() && !posed) return;
  const V3<Real> accel = (mo.v1 - mo.v0) / dt;  // the step's mean acceleration
  V3<Real> x0 = mo.x0, v0 = mo.v0, x1 = mo.x1, v1 = mo.v1;
  Real remaining = dt;
  double ta = posed ? posed->t0() : 0.0;  // the time x0 is at (moving colliders' poses)
  constexpr int kMaxImpactsPerStep = 4;
  bool exhausted = true;  // every impact allowed was used: the last replay is unchecked
  for (int k = 0; k < kMaxImpactsPerStep; ++k) {
    Impact<Real> hit;
    for (const auto& pl : planes) plane_impact(pl, x0, x1, r, hit);
    for (const auto& sp : spheres) sphere_impact(sp, x0, x1, r, hit);
    for (const auto& bx : boxes) box_impact(bx, x0, x1, r, hit);
    if (!meshes.empty()) mesh_impact(meshes, x0, x1, r, hit);
    if (posed)
      for (std::size_t i = 0; i < posed->size(); ++i) posed_impact(*posed, i, ta, x0, x1, r, hit);
    if (hit.s > 1) {
      exhausted = false;
      break;
    }
    const V3<Real> v_at = v0 + hit.s * (v1 - v0);
    if (hit.posed >= 0) {
      // Against a moving surface the rules below hold for the velocity relative to it.
      const auto i = static_cast<std::size_t>(hit.posed);
      const V3<Real> vs = hit.surface_velocity;
      const V3<Real> n = hit.normal;
      if (-(v_at - vs).dot(n) <= -(v1 - v0).dot(n)) {
        // Resting (as on a static mesh, below): the slide is along the body's tangent
        // plane in its own frame, so the particle is carried with the surface, and the
        // relative velocity loses its inward part and friction μ times that.
        const BodyFrame fa = frame_at(*posed, i, ta), f1 = posed->end(i);
        const Eigen::Vector3d y0 = fa.to_body(x0.template cast<double>());
        const Eigen::Vector3d y1 = f1.to_body(x1.template cast<double>());
        Eigen::Vector3d slide = y1 - (y0 + double(hit.s) * (y1 - y0));
        slide -= slide.dot(hit.body_normal) * hit.body_normal;
        const Eigen::Vector3d end = f1.to_world(hit.body_point + slide);
        const V3<Real> vs1 = f1.surface_velocity(end).template cast<Real>();
        const V3<Real> n1 = (f1.rotation * hit.body_normal).template cast<Real>();
        x0 = hit.point;
        ta = hit.time;
        x1 = end.template cast<Real>();
        v0 = v1 = vs1 + stop_inward<Real>(V3<Real>(v1 - vs1), n1, hit.friction);
        remaining = 0;
        continue;
      }
      const V3<Real> v_hit = vs + reflect<Real>(V3<Real>(v_at - vs), hit);
      remaining *= (Real(1) - hit.s);
      ta = hit.time;
      x0 = hit.point;
      v0 = v_hit;
      x1 = x0 + remaining * v_hit + Real(0.5) * remaining * remaining * accel;
      v1 = v_hit + remaining * accel;
      continue;
    }
    if (posed) ta += double(hit.s) * (posed->t1() - ta);
    if (hit.mesh && -v_at.dot(hit.normal) <= -(v1 - v0).dot(hit.normal)) {
      // Resting on the mesh: the particle approaches no faster than the step's own
      // acceleration pushes it in, so the contact holds it for the rest of the step. It
      // takes the step's inward velocity as the normal impulse (friction mu times that:
      // Coulomb's deceleration mu g on a floor) and slides along the tangent plane; the
      // next pass checks that slide (remaining 0: a contact on it stops it there).
      const V3<Real> n = hit.normal;
      V3<Real> slide = x1 - (x0 + hit.s * (x1 - x0));
      slide -= slide.dot(n) * n;
      x0 = hit.point;
      v0 = v1 = stop_inward<Real>(v1, n, hit.friction);
      x1 = x0 + slide;
      remaining = 0;
      continue;
    }
    const V3<Real> v_hit = reflect<Real>(v_at, hit);
    remaining *= (Real(1) - hit.s);
    x0 = hit.point;
    v0 = v_hit;
    x1 = x0 + remaining * v_hit + Real(0.5) * remaining * remaining * accel;
    v1 = v_hit + remaining * accel;
  }
  // A thin mesh has no inside to project out of: a last replay that meets a mesh stops at
  // the contact instead.
  if (exhausted && (!meshes.empty() || posed)) {
    Impact<Real> hit;
    if (!meshes.empty()) mesh_impact(meshes, x0, x1, r, hit);
    if (posed)
      for (std::size_t i = 0; i < posed->size(); ++i)
        if ((*posed)[i].shape == PosedCollider::Shape::Mesh) posed_impact(*posed, i, ta, x0, x1, r, hit);
    if (hit.s <= 1 && hit.posed >= 0) {
      x1 = hit.point;
      v1 = hit.surface_velocity + stop_inward<Real>(V3<Real>(v1 - hit.surface_velocity), hit.normal, hit.friction);
    } else if (hit.s <= 1) {
      x1 = hit.point;
      v1 = stop_inward<Real>(v1, hit.normal, hit.friction);
    }
  }
  // Still inside after the impacts allowed in one step (resting contact, corners):
  // project onto the surface and drop the inward normal velocity.
  for (const auto& pl : planes) {
    const V3<Real> n = to_v3<Real>(pl.normal);
    const Real d = (x1 - to_v3<Real>(pl.point)).dot(n) - r;
    if (d < 0) {
      x1 -= d * n;
      const Real vn = v1.dot(n);
      if (vn < 0) v1 -= vn * n;
    }
  }
  for (const auto& sp : spheres) {
    const V3<Real> c = to_v3<Real>(sp.center);
    const Real big_r = Real(sp.radius) + r;
    V3<Real> n = x1 - c;
    const Real len = n.norm();
    if (len < big_r) {
      n = len > 0 ? V3<Real>(n / len) : V3<Real>(0, 1, 0);
      x1 = c + big_r * n;
      const Real vn = v1.dot(n);
      if (vn < 0) v1 -= vn * n;
    }
  }
  for (const auto& bx : boxes) {
    V3<Real> lo, hi;
    inflated_box(bx, r, lo, hi);
    if (!strictly_inside(x1, lo, hi)) continue;
    int axis;
    Real side;
    nearest_face(x1, lo, hi, axis, side);
    x1[axis] = side > 0 ? hi[axis] : lo[axis];
    if (v1[axis] * side < 0) v1[axis] = 0;
  }
  if (posed) project_out_of_posed(*posed, r, x1, v1);
  mo.x1 = x1;
  mo.v1 = v1;
}

template void resolve_collider_impacts<float>(ParticleMotion<float>&, float, float, const std::vector<Plane>&,
                                              const std::vector<Sphere>&, const std::vector<Box>&,
                                              const std::vector<MeshObstacle>&, const PosedColliders*);
template void resolve_collider_impacts<double>(ParticleMotion<double>&, double, double, const std::vector<Plane>&,
                                               const std::vector<Sphere>&, const std::vector<Box>&,
                                               const std::vector<MeshObstacle>&, const PosedColliders*);

}  // namespace drape::reference
