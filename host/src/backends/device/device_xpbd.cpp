// DeviceBackend: XPBD's three passes (kernels/common/dr_xpbd.h), each one launch over the slots.
#include <string>

#include "backends/device/device_backend.hpp"
#include "drape/error.hpp"

namespace drape::device {

using K = KernelId;

void DeviceBackend::xpbd_predict(const DeviceVector& u0, DeviceVector& u1, double h) {
  const DeviceArray& a = state_of(u0);
  DeviceArray& b = state_of(u1);
  if (n_ == 0) return;
  launch(K::dr_xpbd_predict, n_, n_, a.buf, b.buf, RealArg{h}, gravity_arg(), RealArg{drag_});
}

void DeviceBackend::xpbd_sweep(const DeviceVector& prev, const DeviceVector& from, DeviceVector& to,
                               DeviceVector& lambda, double h, bool first) {
  const DeviceArray& p = state_of(prev);
  const DeviceArray& f = state_of(from);
  DeviceArray& t = state_of(to);
  // One entry a link end: the kernel indexes it by link, so a short vector would be
  // written past its end.
  const std::int64_t links = link_count_;
  lambda.renew_stamp();
  auto& l = static_cast<DeviceArray&>(lambda);
  if (l.count < links)
    throw Error(ExitCode::Failure, api_ + ": xpbd_sweep needs one lambda entry per spring link end (" +
                                       std::to_string(links) + "), got " + std::to_string(l.count));
  if (n_ == 0) return;
  launch(K::dr_xpbd_sweep, n_, n_, p.buf, f.buf, t.buf, links > 0 ? l.buf : dummy_, RealArg{h}, first ? 1 : 0,
         offsets_, other_, params_);
}

void DeviceBackend::xpbd_velocity(const DeviceVector& prev, DeviceVector& state, double h) {
  const DeviceArray& p = state_of(prev);
  DeviceArray& s = state_of(state);
  if (n_ == 0) return;
  launch(K::dr_xpbd_velocity, n_, n_, p.buf, s.buf, RealArg{h});
}

}  // namespace drape::device
