// Kernel arguments as the device backend writes them: each launch lists its arguments in
// the kernel's order (dr_kernels.h), and these turn each into a KernelArg. The argument
// groups (GridArgs, CrossArgs, ForceArgs) stand for the several arguments that the
// kernels' DR_GRID_ARGS, DR_CROSS_ARGS and DR_FORCE_ARGS declare.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>

#include "backends/device/compute_context.hpp"

namespace drape::device {

// Scalars that the context converts to the kernel's precision.
struct RealArg {
  double v;
};
struct AccArg {
  double v;
};
struct Real4Arg {
  double x, y, z, w;
};
struct UIntArg {
  std::uint32_t v;
};

struct GridArgs {
  std::int32_t mode;
  std::int64_t dx, dy, dz;
  UIntArg mask;
  std::int64_t b, m;
};
struct CrossArgs {
  std::int32_t side;
  std::int64_t cb, cm;
  void *own_cells, *other_start, *other_end, *other_index;
};
// The DEM neighbour list of a force evaluation (cap 0: scan the cells).
struct ListArgs {
  void* nbr;
  std::int64_t cap;
};
// The SPH kernel of a fluid launch (DR_SPH_ARGS: cubic 0 / Wendland 1, support, spacing)
// and its neighbour rows (DR_ROWS_ARGS).
struct SphArgs {
  std::int32_t wendland;
  double h, spacing;
};
struct RowsArgs {
  void *nbr, *count;
  std::int64_t cap;
};
struct ForceArgs {
  std::int32_t has_tris;
  void *tri_offsets, *vertex_tris, *tri_v, *tri_param;
  std::int32_t dem;
  GridArgs grid;
  void *radius, *cells, *start, *end;
  ListArgs list;
  Real4Arg contact_param;
};

// The arguments of one launch, in order.
class ArgList {
 public:
  static constexpr int kMax = 48;
  const KernelArg* data() const { return args_.data(); }
  int size() const { return count_; }

  void add(void* buffer) { next(KernelArg::Kind::Buffer).buffer = buffer; }
  void add(const Buffer& buffer) { add(buffer.get()); }
  void add(std::int32_t v) { next(KernelArg::Kind::Int32).integer = v; }
  void add(std::int64_t v) { next(KernelArg::Kind::Int64).integer = v; }
  void add(UIntArg v) { next(KernelArg::Kind::UInt32).integer = v.v; }
  void add(RealArg v) { next(KernelArg::Kind::Real).real[0] = v.v; }
  void add(AccArg v) { next(KernelArg::Kind::Acc).real[0] = v.v; }
  void add(Real4Arg v) {
    KernelArg& a = next(KernelArg::Kind::Real4);
    a.real[0] = v.x, a.real[1] = v.y, a.real[2] = v.z, a.real[3] = v.w;
  }
  void add(const GridArgs& g) { add(g.mode), add(g.dx), add(g.dy), add(g.dz), add(g.mask), add(g.b), add(g.m); }
  void add(const CrossArgs& x) {
    add(x.side), add(x.cb), add(x.cm), add(x.own_cells), add(x.other_start), add(x.other_end), add(x.other_index);
  }
  void add(const SphArgs& k) { add(k.wendland), add(RealArg{k.h}), add(RealArg{k.spacing}); }
  void add(const RowsArgs& r) { add(r.nbr), add(r.count), add(r.cap); }
  void add(const ForceArgs& f) {
    add(f.has_tris), add(f.tri_offsets), add(f.vertex_tris), add(f.tri_v), add(f.tri_param), add(f.dem);
    add(f.grid), add(f.radius), add(f.cells), add(f.start), add(f.end), add(f.list.nbr), add(f.list.cap);
    add(f.contact_param);
  }

 private:
  KernelArg& next(KernelArg::Kind kind) {
    if (count_ == kMax) throw std::logic_error("device: more than 48 kernel arguments");
    KernelArg& a = args_[static_cast<std::size_t>(count_++)];
    a.kind = kind;
    return a;
  }
  std::array<KernelArg, kMax> args_{};
  int count_ = 0;
};

template <typename... Args>
ArgList arg_list(const Args&... args) {
  ArgList list;
  (list.add(args), ...);
  return list;
}

}  // namespace drape::device
