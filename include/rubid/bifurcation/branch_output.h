// The branches of a continuation as a user reads them: one row per point in um pk-pk, rpm and
// degrees (CSV), or the same columns per branch with the Floquet multipliers and the orbit's
// state at the keyphasor mark (HDF5).
#pragma once

#include <iosfwd>
#include <string>

#include "rubid/bifurcation/continuation.h"

namespace rubid {

// The CSV columns, in order.
extern const char* const kBranchCsvHeader;

// Rows of every branch: branch, speed_rpm, pp_x_um, pp_y_um, amp_1x_x_um, phase_1x_x_deg,
// amp_1x_y_um, phase_1x_y_deg, period_revs, contacts_per_period, stable, max_abs_multiplier,
// bifurcation (phases unwrapped along each branch). A parameter continuation (param: its name)
// has the parameter's value after `branch`, in SI, named with its unit ("Kc_N_m", "d_m", "mu_1").
void WriteBranchCsv(std::ostream& os, const BranchSet& set, const std::string& param = "");

// The CSV column of a continued parameter: "Kc_N_m".
std::string ParameterColumn(const std::string& param);

// The HDF5 file: attributes format = "rubid-branch", law, the model's parameters (SI) and the
// speed range; a group branch_<id> per branch with the CSV's columns as datasets (bifurcation as
// codes 0 none, 1 fold, 2 period-doubling, 3 neimark-sacker, 4 grazing), multipliers_re and
// multipliers_im (points x 4, by decreasing modulus) and state_si (points x 4: x, y m; x', y' m/s).
// A parameter continuation (param non-empty): attribute parameter, from/to in SI, and a dataset
// parameter_si per branch.
// Written through a temporary and renamed (util/atomic_write.h); false with error naming the path.
bool WriteBranchH5(const std::string& path, const BranchSet& set, const Model& model,
                   double from, double to, std::string* error, const std::string& param = "");

}  // namespace rubid
