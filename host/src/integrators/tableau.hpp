// Butcher tableaus of the explicit Runge–Kutta schemes. Cash–Karp 5(4) is the table the
// lecture notes print under the name "Dormand–Prince", corrected as docs/numerics.md
// says (corrections 2 and 8: the Δt in stage 5, and a63 = +575/13824; printed negative it
// breaks the row-sum condition sum_j a6j = c6 = 7/8; Fehlberg-type order conditions and
// our order-5 convergence test confirm the sign); Dormand–Prince 5(4) is the pair the
// notes meant by "ode45" (FSAL: its last stage is the next step's first).
#pragma once

#include <vector>

namespace drape {

struct ButcherTableau {
  int stages = 0;
  std::vector<std::vector<double>> a;  // a[i][j], j < i
  std::vector<double> b;               // weights of the propagated solution
  std::vector<double> b_error;         // b − b̂ (embedded pairs), empty otherwise
  int order = 0;                       // of the propagated solution
  int error_order = 0;                 // lower order of the pair (for the controller)
  bool fsal = false;
};

const ButcherTableau& rk4_tableau();
const ButcherTableau& dopri5_tableau();
const ButcherTableau& cash_karp_tableau();

}  // namespace drape
