#include "cpu_reference/fluid_boundary.hpp"

#include <cmath>

namespace drape::reference {

template <typename Real>
void push_out_of_colliders(Eigen::Matrix<Real, 3, 1>& p, Real radius, const std::vector<Plane>& planes,
                           const std::vector<Sphere>& spheres, const std::vector<Box>& boxes) {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  for (const Plane& plane : planes) {
    const V3 n(Real(plane.normal[0]), Real(plane.normal[1]), Real(plane.normal[2]));
    const V3 o(Real(plane.point[0]), Real(plane.point[1]), Real(plane.point[2]));
    const Real depth = (p - o).dot(n) - radius;
    if (depth < Real(0)) p -= depth * n;
  }
  for (const Sphere& sphere : spheres) {
    const V3 c(Real(sphere.center[0]), Real(sphere.center[1]), Real(sphere.center[2]));
    const Real reach = Real(sphere.radius) + radius;
    const V3 d = p - c;
    const Real r = d.norm();
    if (r >= reach) continue;
    p = r > Real(0) ? V3(c + (reach / r) * d) : V3(c + V3(0, reach, 0));  // at the centre: out upwards
  }
  for (const Box& box : boxes) {
    V3 local;
    Real least = Real(-1);
    int axis = 0;
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      local[a] = p[a] - Real(box.center[static_cast<std::size_t>(a)]);
      const Real room = Real(box.half_extents[static_cast<std::size_t>(a)]) + radius - std::abs(local[a]);
      if (room <= Real(0)) inside = false;
      if (least < Real(0) || room < least) {
        least = room;
        axis = a;
      }
    }
    if (!inside) continue;
    p[axis] += local[axis] >= Real(0) ? least : -least;  // through the nearest face
  }
}

template void push_out_of_colliders<float>(Eigen::Matrix<float, 3, 1>&, float, const std::vector<Plane>&,
                                           const std::vector<Sphere>&, const std::vector<Box>&);
template void push_out_of_colliders<double>(Eigen::Matrix<double, 3, 1>&, double, const std::vector<Plane>&,
                                            const std::vector<Sphere>&, const std::vector<Box>&);

}  // namespace drape::reference
