#include "rubid/bifurcation/branch_output.h"

#include <hdf5.h>

#include <ostream>
#include <stdexcept>
#include <vector>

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

struct H5Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

hid_t Check(hid_t id, const std::string& what) {
  if (id < 0) throw H5Error(what);
  return id;
}

struct Closer {
  hid_t id;
  ~Closer() {
    if (id < 0) return;
    switch (H5Iget_type(id)) {
      case H5I_FILE: H5Fclose(id); break;
      case H5I_GROUP: H5Gclose(id); break;
      case H5I_DATASET: H5Dclose(id); break;
      case H5I_DATASPACE: H5Sclose(id); break;
      case H5I_DATATYPE: H5Tclose(id); break;
      case H5I_ATTR: H5Aclose(id); break;
      default: break;
    }
  }
};

void Attr(hid_t obj, const std::string& name, double v) {
  Closer space{Check(H5Screate(H5S_SCALAR), "dataspace")};
  Closer a{Check(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT),
                 "attribute " + name)};
  Check(H5Awrite(a.id, H5T_NATIVE_DOUBLE, &v), "write attribute " + name);
}

void Attr(hid_t obj, const std::string& name, const std::string& v) {
  Closer type{Check(H5Tcopy(H5T_C_S1), "string type")};
  H5Tset_size(type.id, std::max<size_t>(1, v.size()));
  H5Tset_cset(type.id, H5T_CSET_UTF8);
  Closer space{Check(H5Screate(H5S_SCALAR), "dataspace")};
  Closer a{Check(H5Acreate2(obj, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT),
                 "attribute " + name)};
  const std::string s = v.empty() ? std::string(1, '\0') : v;
  Check(H5Awrite(a.id, type.id, s.data()), "write attribute " + name);
}

// A 1-D (cols = 0) or 2-D (rows x cols) dataset of doubles.
void Dataset(hid_t parent, const std::string& name, const std::vector<double>& v, size_t cols = 0) {
  hsize_t dims[2] = {cols ? v.size() / cols : v.size(), cols};
  Closer space{Check(H5Screate_simple(cols ? 2 : 1, dims, nullptr), "dataspace " + name)};
  Closer d{Check(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT),
                 "dataset " + name)};
  if (!v.empty())
    Check(H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
}

void WriteBranchGroup(hid_t file, const Branch& b, bool param) {
  Closer g{Check(H5Gcreate2(file, ("branch_" + std::to_string(b.id)).c_str(), H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT), "create group")};
  Attr(g.id, "period_revs", static_cast<double>(b.period_revs));
  Attr(g.id, "end", b.end);
  // A branch switched onto at a period doubling: the branch it was born from and where (0: seeded).
  Attr(g.id, "from_branch", static_cast<double>(b.from_branch));
  Attr(g.id, "from_rpm", b.from_rpm);
  const Columns c = MakeColumns(b);
  const std::pair<const char*, const std::vector<double>*> cols[] = {
      {"speed_rpm", &c.speed}, {"pp_x_um", &c.pp_x}, {"pp_y_um", &c.pp_y},
      {"amp_1x_x_um", &c.a1x}, {"phase_1x_x_deg", &c.p1x}, {"amp_1x_y_um", &c.a1y},
      {"phase_1x_y_deg", &c.p1y}, {"period_revs", &c.period},
      {"contacts_per_period", &c.contacts}, {"stable", &c.stable},
      {"max_abs_multiplier", &c.max_mu}, {"bifurcation", &c.code}};
  for (const auto& [name, v] : cols) Dataset(g.id, name, *v);
  if (param) Dataset(g.id, "parameter_si", c.parameter);
  std::vector<double> re, im, state;
  for (const BranchPoint& p : b.points) {
    for (int i = 0; i < 4; ++i) {
      re.push_back(p.orbit.multipliers[i].real());
      im.push_back(p.orbit.multipliers[i].imag());
    }
    state.insert(state.end(), {p.orbit.state.x, p.orbit.state.y, p.orbit.state.vx, p.orbit.state.vy});
  }
  Dataset(g.id, "multipliers_re", re, 4);
  Dataset(g.id, "multipliers_im", im, 4);
  Dataset(g.id, "state_si", state, 4);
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
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    Closer f{Check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create " + tmp)};
    Attr(f.id, "format", std::string("rubid-branch"));
    Attr(f.id, "format_version", 1.0);
    Attr(f.id, "rubid_version", std::string(RUBID_VERSION));
    Attr(f.id, "law", std::string(LawName(model.law)));
    if (param.empty()) {
      Attr(f.id, "from_rpm", from);
      Attr(f.id, "to_rpm", to);
    } else {
      Attr(f.id, "parameter", param);
      Attr(f.id, "from_si", from);
      Attr(f.id, "to_si", to);
    }
    Attr(f.id, "bifurcation_codes",
         std::string("0 none, 1 fold, 2 period-doubling, 3 neimark-sacker, 4 grazing"));
    Model m = model;
    for (const std::string& name : ParameterNames()) Attr(f.id, name, *FindParameter(m, name));
    for (const Branch& b : set.branches) WriteBranchGroup(f.id, b, !param.empty());
    if (H5Fflush(f.id, H5F_SCOPE_GLOBAL) < 0) throw H5Error("flush " + tmp);
  } catch (const std::exception& e) {
    *error = path + ": " + e.what();
    return false;
  }
  return temporary.Commit(error);
}

}  // namespace rubid
