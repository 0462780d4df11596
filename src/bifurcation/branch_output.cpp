#include "rubid/bifurcation/branch_output.h"

#include <hdf5.h>

#include <exception>
#include <mutex>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "measurements/hdf5_io.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/hdf5_lock.h"
#include "rubid/version.h"

namespace rubid {
namespace {

// A branch's user-facing columns (um, deg), phases unwrapped along it.
struct Columns {
  std::vector<double> parameter, speed, pp_x, pp_y, a1x, p1x, a1y, p1y, period, contacts, stable, max_mu, code;
};

Columns MakeColumns(const Branch& b) {
  Columns c;
  for (const BranchPoint& p : b.points) {
    const Features& f = p.features;
    c.parameter.push_back(p.parameter);
    c.speed.push_back(p.orbit.speed_rpm);
    c.pp_x.push_back(f.pp_x * 1e6);
    c.pp_y.push_back(f.pp_y * 1e6);
    c.a1x.push_back(f.amp_1x_x * 1e6);
    c.p1x.push_back(f.phase_1x_x);
    c.a1y.push_back(f.amp_1x_y * 1e6);
    c.p1y.push_back(f.phase_1x_y);
    c.period.push_back(p.orbit.period_revs);
    c.contacts.push_back(p.orbit.contacts_per_period);
    c.stable.push_back(p.orbit.stable ? 1 : 0);
    c.max_mu.push_back(p.orbit.max_abs_multiplier);
    c.code.push_back(static_cast<int>(p.bifurcation));
  }
  UnwrapPhaseDeg(&c.p1x);
  UnwrapPhaseDeg(&c.p1y);
  return c;
}

void WriteBranchGroup(hid_t file, const Branch& b, bool param) {
  const h5::Handle g = h5::CreateGroup(file, "branch_" + std::to_string(b.id));
  h5::WriteAttr(g.get(), "period_revs", static_cast<double>(b.period_revs));
  h5::WriteAttr(g.get(), "end", b.end);
  // A branch switched onto at a period doubling: the branch it was born from and where (0: seeded).
  h5::WriteAttr(g.get(), "from_branch", static_cast<double>(b.from_branch));
  h5::WriteAttr(g.get(), "from_rpm", b.from_rpm);
  const Columns c = MakeColumns(b);
  const std::pair<const char*, const std::vector<double>*> cols[] = {
      {"speed_rpm", &c.speed}, {"pp_x_um", &c.pp_x}, {"pp_y_um", &c.pp_y},
      {"amp_1x_x_um", &c.a1x}, {"phase_1x_x_deg", &c.p1x}, {"amp_1x_y_um", &c.a1y},
      {"phase_1x_y_deg", &c.p1y}, {"period_revs", &c.period},
      {"contacts_per_period", &c.contacts}, {"stable", &c.stable},
      {"max_abs_multiplier", &c.max_mu}, {"bifurcation", &c.code}};
  for (const auto& [name, v] : cols) h5::WriteDoubles(g.get(), name, *v, {});
  if (param) h5::WriteDoubles(g.get(), "parameter_si", c.parameter, {});
  std::vector<double> re, im, state;
  for (const BranchPoint& p : b.points) {
    for (int i = 0; i < 4; ++i) {
      re.push_back(p.orbit.multipliers[i].real());
      im.push_back(p.orbit.multipliers[i].imag());
    }
    state.insert(state.end(), {p.orbit.state.x, p.orbit.state.y, p.orbit.state.vx, p.orbit.state.vy});
  }
  const size_t n = b.points.size();
  h5::WriteDoubles2D(g.get(), "multipliers_re", re, n, 4);
  h5::WriteDoubles2D(g.get(), "multipliers_im", im, n, 4);
  h5::WriteDoubles2D(g.get(), "state_si", state, n, 4);
}

}  // namespace

const char* const kBranchCsvHeader =
    "branch,speed_rpm,pp_x_um,pp_y_um,amp_1x_x_um,phase_1x_x_deg,amp_1x_y_um,phase_1x_y_deg,"
    "period_revs,contacts_per_period,stable,max_abs_multiplier,bifurcation";

std::string ParameterColumn(const std::string& param) {
  std::string unit(ParameterUnit(param));
  for (char& ch : unit) {
    if (ch == '/') ch = '_';
  }
  return param + "_" + (unit == "-" ? std::string("1") : unit);
}

void WriteBranchCsv(std::ostream& os, const BranchSet& set, const std::string& param) {
  const std::string head = kBranchCsvHeader;
  if (param.empty()) {
    os << head << '\n';
  } else {
    os << "branch," << ParameterColumn(param) << head.substr(head.find(',')) << '\n';
  }
  os.precision(10);
  for (const Branch& b : set.branches) {
    const Columns c = MakeColumns(b);
    for (size_t i = 0; i < b.points.size(); ++i) {
      os << b.id << ',';
      if (!param.empty()) os << c.parameter[i] << ',';
      os << c.speed[i] << ',' << c.pp_x[i] << ',' << c.pp_y[i] << ',' << c.a1x[i]
         << ',' << c.p1x[i] << ',' << c.a1y[i] << ',' << c.p1y[i] << ',' << c.period[i] << ','
         << c.contacts[i] << ',' << c.stable[i] << ',' << c.max_mu[i] << ','
         << BifurcationName(b.points[i].bifurcation) << '\n';
    }
  }
}

bool WriteBranchH5(const std::string& path, const BranchSet& set, const Model& model,
                   double from, double to, std::string* error, const std::string& param) {
  TemporaryFile temporary(path);
  if (!temporary.Ready(error)) return false;
  const std::string tmp = temporary.path();
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());  // util/hdf5_lock.h
  h5::Silence();
  try {
    h5::Handle f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f.valid()) h5::Fail("create " + tmp);
    h5::WriteAttr(f.get(), "format", std::string("rubid-branch"));
    h5::WriteAttr(f.get(), "format_version", 1.0);
    h5::WriteAttr(f.get(), "rubid_version", std::string(RUBID_VERSION));
    h5::WriteAttr(f.get(), "law", std::string(LawName(model.law)));
    if (param.empty()) {
      h5::WriteAttr(f.get(), "from_rpm", from);
      h5::WriteAttr(f.get(), "to_rpm", to);
    } else {
      h5::WriteAttr(f.get(), "parameter", param);
      h5::WriteAttr(f.get(), "from_si", from);
      h5::WriteAttr(f.get(), "to_si", to);
    }
    h5::WriteAttr(f.get(), "bifurcation_codes",
                  std::string("0 none, 1 fold, 2 period-doubling, 3 neimark-sacker, 4 grazing"));
    Model m = model;
    for (const std::string& name : ParameterNames()) h5::WriteAttr(f.get(), name, *FindParameter(m, name));
    for (const Branch& b : set.branches) WriteBranchGroup(f.get(), b, !param.empty());
    f.Close("close " + tmp);
  } catch (const std::exception& e) {  // h5::H5Failure, or no memory
    *error = path + ": " + e.what();
    return false;
  }
  return temporary.Commit(error);
}

}  // namespace rubid
