// Cloth becomes particles and springs: each Cloth of a scene is expanded into its vertices
// (particle ids after the declared particles, cloth by cloth, row-major r · cols + c for
// a grid, the file's order for a mesh), its springs and its surface triangles.
//
// Grid springs (the classic mass-spring cloth model): structural to the 4 direct neighbours, shear to the
// 4 diagonal ones, bend to the 4 vertices two apart along rows and columns (and with
// "diagonal": true also the 4 two apart along the diagonals: 8 in all). Mesh
// springs: structural on every edge, bend across every interior edge (shared by exactly
// two triangles) between the two opposite vertices. Rest lengths are the initial
// distances. Each vertex weighs total_mass / vertex count; pinned vertices get inverse
// mass 0; the collision radius of a vertex is the cloth's thickness.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"

namespace drape {

struct ClothSurfaces {
  // Every cloth triangle as particle ids (two per grid quad, oriented along u × v; a
  // mesh's faces as in the file), and the cloth it belongs to.
  std::vector<std::array<std::int64_t, 3>> triangles;
  std::vector<std::int32_t> cloth_of_triangle;
  std::vector<Cloth> cloths;  // the cloths as given (wind, drag, thickness ...)
  std::int64_t first_id = 0;  // id of the first cloth vertex
  std::int64_t vertex_count = 0;
  bool empty() const { return cloths.empty(); }
};

// Appends the cloths' vertices (as particle groups) and springs to `scene` and clears
// scene.cloths, so that a scene built from it does not expand them twice. Throws
// Error(BadInput) on a cloth a host program built inconsistently (the parser checks the
// same things for JSON scenes).
ClothSurfaces expand_cloths(Scene& scene);

// Fills the aerodynamic triangles (those of cloths with drag > 0) and the per-vertex
// triangle lists (CSR) of `desc`, mapping particle ids to slots by `slot_of_id`.
void attach_cloth_aerodynamics(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                               SystemDesc& desc);

// Fills the self-collision data of `desc` (feature "cloth_self_collision", see SystemDesc):
// the slots of the vertices of every cloth with self_collision on and, per vertex, the
// vertices of its own cloth it must not repel: those at most kSelfExclusionRings edges
// away in the cloth's triangle mesh (its direct neighbours and theirs), which the
// springs keep near at rest and which may legitimately come closer than the thickness
// where the cloth bends. Vertices of different cloths are never excluded. Throws
// Error(BadInput) if such a vertex sits in the range of slots the contacts reorder (a
// vertex in no spring).
inline constexpr int kSelfExclusionRings = 2;
void attach_cloth_self_collision(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                                 SystemDesc& desc);

// Fills desc.cloth_triangles (feature "cloth_triangle_collision") with the triangles of
// every cloth whose self_collision model is "triangles", as slots, each with its cloth's
// thickness (self_collision_thickness, or kTriangleThicknessFraction × the spacing, a
// mesh's mean edge length).
void attach_cloth_triangle_collision(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                                     SystemDesc& desc);

// The thickness the triangles model uses for `cloth`.
double triangle_collision_thickness(const Cloth& cloth);

// Fills desc.contacts.cloth_begin / cloth_end (cloth against free particles, see
// ContactDesc) with the slots of every cloth vertex when `enabled` and contacts are on:
// spring ends are placed before the free particles in id order, so the cloth vertices'
// slots form one range. Throws Error(BadInput) if a vertex is in no spring (it would sit
// in the reordered range).
void attach_cloth_contacts(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id, bool enabled,
                           SystemDesc& desc);

// Grid vertex index of (r, c).
inline std::int64_t grid_vertex(const Cloth& cloth, std::int64_t r, std::int64_t c) { return r * cloth.cols + c; }

}  // namespace drape
