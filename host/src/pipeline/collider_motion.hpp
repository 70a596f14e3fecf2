// Colliders as the backends receive them: a motion of one key is a fixed pose, so it is
// folded into the collider's placement here and the collider is static (the same bits as
// the collider written with that placement). Motions of two keys or more stay.
#pragma once

#include "backends/backend.hpp"
#include "drape/scene.hpp"

namespace drape {

Sphere placed_sphere(const Sphere& sphere);
Box placed_box(const Box& box);
CollisionMesh placed_mesh(const MeshCollider& mesh);

// Whether a collider moves (a motion of two keys or more) or a box is turned.
inline bool moves(const std::vector<MotionKey>& motion) { return motion.size() >= 2; }
inline bool is_turned(const Box& box) {
  return !(box.rotation[0] == 1.0 && box.rotation[1] == 0.0 && box.rotation[2] == 0.0 && box.rotation[3] == 0.0);
}

}  // namespace drape
