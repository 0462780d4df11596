#include "rubid/measurements/store.h"

#include <cerrno>
#include <filesystem>

#include "hdf5_io.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/hdf5_lock.h"
#include "isolate.h"
#include "rubid/version.h"

namespace rubid {
namespace fs = std::filesystem;
using h5::H5Failure;
using h5::Handle;

namespace {

Handle OpenFile(const std::string& path, unsigned flags) {
  const hid_t id = H5Fopen(path.c_str(), flags, H5P_DEFAULT);
  if (id < 0) {
    const std::string msg = h5::TakeMessage();
    throw H5Failure("cannot open as HDF5 (truncated or damaged?)" +
                    (msg.empty() ? std::string() : ": HDF5 says '" + msg + "'"));
  }
  return Handle(id, H5Fclose);
}

// Opens a store read-only after checking what kind of file it is.
Handle OpenStore(const std::string& path, unsigned flags = H5F_ACC_RDONLY) {
  h5::Silence();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw H5Failure("no such file");
  if (!fs::is_regular_file(path, ec)) throw H5Failure("not a regular file");
  if (fs::file_size(path, ec) == 0) throw H5Failure("empty file (0 bytes)");
  const htri_t is_h5 = H5Fis_hdf5(path.c_str());
  h5::TakeMessage();
  if (is_h5 <= 0) throw H5Failure("not an HDF5 file");
  Handle f = OpenFile(path, flags);
  if (!h5::HasAttr(f.get(), "format"))
    throw H5Failure("an HDF5 file, but not a rubid measurement store (no 'format' attribute at /)");
  const std::string format = h5::ReadAttrString(f.get(), "format");
  if (format != kStoreFormat)
    throw H5Failure("format is '" + format + "', not '" + kStoreFormat + "'");
  if (!h5::HasAttr(f.get(), "format_version"))
    throw H5Failure("no 'format_version' attribute at /");
  const std::int64_t version = h5::ReadAttrInt(f.get(), "format_version");
  if (version != kStoreFormatVersion)
    throw H5Failure("format_version " + std::to_string(version) + ": this rubid reads version " +
                    std::to_string(kStoreFormatVersion) + " only");
  if (!h5::Exists(f.get(), "sweeps")) throw H5Failure("no /sweeps group");
  return f;
}

// full_spectrum/: the order grid and one line of amplitudes per reduced row (row-major).
void WriteFullSpectrum(hid_t sweep, const FullSpectrumTable& t, std::size_t rows) {
  if (t.order.empty() && rows == 0) return;
  if (t.order.empty() || t.amp_pp_um.size() != rows * t.order.size() || t.n_revs.size() != rows)
    throw H5Failure("full spectrum: " + std::to_string(t.rows()) + " lines for " + std::to_string(rows) +
                    " reduced rows");
  Handle g = h5::CreateGroup(sweep, "full_spectrum");
  h5::WriteAttr(g.get(), "window", t.window);
  h5::WriteAttr(g.get(), "rows", static_cast<std::int64_t>(rows));
  h5::WriteDoubles(g.get(), "order", t.order, h5::Compression{});
  h5::WriteDoubles(g.get(), "amp_pp_um", t.amp_pp_um, h5::Compression{});
  h5::WriteInts(g.get(), "n_revs", std::vector<double>(t.n_revs.begin(), t.n_revs.end()));
  for (const char* name : {"order", "amp_pp_um", "n_revs"}) {
    Handle d(H5Dopen2(g.get(), name, H5P_DEFAULT), H5Dclose);
    h5::WriteAttr(d.get(), "unit", std::string(name[0] == 'o' ? "X" : name[0] == 'a' ? "um" : "rev"));
  }
}

FullSpectrumTable ReadFullSpectrum(hid_t sweep, std::size_t rows) {
  Handle g = h5::OpenGroup(sweep, "full_spectrum");
  FullSpectrumTable t;
  if (h5::HasAttr(g.get(), "window")) t.window = h5::ReadAttrString(g.get(), "window");
  t.order = h5::ReadDoubles(g.get(), "order");
  t.amp_pp_um = h5::ReadDoubles(g.get(), "amp_pp_um");
  const std::vector<double> n = h5::ReadDoubles(g.get(), "n_revs");
  for (double v : n) {
    if (!(v >= 0 && v <= 1e9)) throw H5Failure("full_spectrum/n_revs: " + std::to_string(v) + " is not a count");
    t.n_revs.push_back(static_cast<int>(v));
  }
  if (t.order.empty() || t.amp_pp_um.size() != rows * t.order.size() || n.size() != rows)
    throw H5Failure("full_spectrum: amp_pp_um has " + std::to_string(t.amp_pp_um.size()) + " values, n_revs " +
                    std::to_string(n.size()) + ", for " + std::to_string(rows) + " rows x " +
                    std::to_string(t.order.size()) + " orders");
  return t;
}

void WriteSweep(hid_t sweeps, const Sweep& sw, const StoreOptions& options) {
  const SweepInfo& in = sw.info;
  std::string why;
  if (!IsValidSweepName(in.name, &why)) throw H5Failure(why);
  if (h5::Exists(sweeps, in.name)) throw H5Failure("a sweep named '" + in.name + "' exists");
  Handle g = h5::CreateGroup(sweeps, in.name);
  const hid_t id = g.get();
  h5::WriteAttr(id, "synthetic", in.synthetic ? 1 : 0);
  h5::WriteAttr(id, "clearance_m", in.clearance_m);
  h5::WriteAttr(id, "direction", std::string(DirectionName(in.direction)));
  h5::WriteAttr(id, "probe_angles_deg", std::vector<double>{in.probe_angle_x_deg, in.probe_angle_y_deg});
  h5::WriteAttr(id, "source_file", in.source);
  h5::WriteAttr(id, "rig_m_kg", in.rig_m_kg);
  h5::WriteAttr(id, "rig_c_kg_per_s", in.rig_c_kg_per_s);
  h5::WriteAttr(id, "rig_k_N_per_m", in.rig_k_N_per_m);
  h5::WriteAttr(id, "bin_rpm", in.bin_rpm);
  h5::WriteAttr(id, "samples_per_rev", in.samples_per_rev);
  h5::WriteAttr(id, "slow_roll", in.slow_roll);
  h5::WriteAttr(id, "noise_estimate_m", in.noise_estimate_m);
  if (in.hold_settle_revs > 0) h5::WriteAttr(id, "hold_settle_revs", in.hold_settle_revs);
  h5::WriteStrings(id, "findings", in.findings);

  if (!in.synthesis.empty()) {
    Handle s = h5::CreateGroup(id, "synthesis");
    for (const NamedValue& nv : in.synthesis)
      std::visit([&](const auto& v) { h5::WriteAttr(s.get(), nv.name, v); }, nv.value);
  }

  Handle red = h5::CreateGroup(id, "reduced");
  h5::WriteAttr(red.get(), "rows", static_cast<std::int64_t>(sw.reduced.rows()));
  for (const ReducedColumn& c : sw.reduced.columns) {
    if (c.values.size() != sw.reduced.rows())
      throw H5Failure("reduced column '" + c.name + "' has another length than the others");
    if (c.integer) h5::WriteInts(red.get(), c.name, c.values);
    else h5::WriteDoubles(red.get(), c.name, c.values, h5::Compression{});
    Handle d(H5Dopen2(red.get(), c.name.c_str(), H5P_DEFAULT), H5Dclose);
    h5::WriteAttr(d.get(), "unit", c.unit);
    h5::WriteAttr(d.get(), "description", c.description);
  }

  if (sw.full_spectrum) WriteFullSpectrum(id, *sw.full_spectrum, sw.reduced.rows());

  if (!sw.revolution_start_s.empty()) {
    if (sw.revolution_used.size() + 1 != sw.revolution_start_s.size())
      throw H5Failure("revolutions: used flags do not match the start times");
    Handle r = h5::CreateGroup(id, "revolutions");
    h5::WriteDoubles(r.get(), "start_s", sw.revolution_start_s, h5::Compression{});
    h5::WriteBytes(r.get(), "used", sw.revolution_used);
    if (!sw.angle_start_s.empty()) {
      if (sw.angle_start_s.size() != sw.revolution_start_s.size())
        throw H5Failure("revolutions: estimated marks do not match the detected ones");
      h5::WriteDoubles(r.get(), "angle_start_s", sw.angle_start_s, h5::Compression{});
      h5::WriteDoubles(r.get(), "angle_breaks_rev", sw.angle_breaks_rev, h5::Compression{});
      h5::WriteAttr(r.get(), "angle_sample_interval_s", sw.angle_sample_interval_s);
    }
  }

  if (sw.raw) {
    const RawRecord& raw = *sw.raw;
    const std::size_t n = raw.size();
    const std::vector<float>& ref =
        raw.reference == SpeedReference::kKeyphasor ? raw.keyphasor_V : raw.speed_rpm;
    if (raw.x_m.size() != n || raw.y_m.size() != n || ref.size() != n)
      throw H5Failure("raw channels of unequal length");
    const h5::Compression comp{options.deflate_level, options.chunk_rows};
    Handle r = h5::CreateGroup(id, "raw");
    auto unit = [&](const std::string& name, const std::string& u) {
      Handle d(H5Dopen2(r.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
      h5::WriteAttr(d.get(), "unit", u);
    };
    h5::WriteDoubles(r.get(), "time_s", raw.time_s, comp);
    unit("time_s", "s");
    h5::WriteFloats(r.get(), "x_m", raw.x_m, comp);
    unit("x_m", "m");
    h5::WriteFloats(r.get(), "y_m", raw.y_m, comp);
    unit("y_m", "m");
    if (raw.reference == SpeedReference::kKeyphasor) {
      h5::WriteFloats(r.get(), "keyphasor_V", ref, comp);
      unit("keyphasor_V", "V");
    } else {
      h5::WriteFloats(r.get(), "speed_rpm", ref, comp);
      unit("speed_rpm", "rpm");
    }
  }
  g.Close("closing sweep " + in.name);
}

void WriteRoot(hid_t f, bool synthetic) {
  h5::WriteAttr(f, "format", std::string(kStoreFormat));
  h5::WriteAttr(f, "format_version", kStoreFormatVersion);
  h5::WriteAttr(f, "synthetic", synthetic ? 1 : 0);
  h5::WriteAttr(f, "created_by", std::string("rubid ") + RUBID_VERSION);
  h5::WriteAttr(f, "description",
                std::string("rubid measurement store: gap-sensor sweeps of a rotor rig, raw and "
                            "reduced per speed bin; see docs/measurement-format.md"));
}

Handle CreateFile(const std::string& path) {
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_link_creation_order(fcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_EXCL, fcpl.get(), H5P_DEFAULT);
  if (id < 0) h5::Fail("cannot create " + path);
  return Handle(id, H5Fclose);
}

RawRecord ReadRawGroup(hid_t sweep, const std::string& source) {
  Handle r = h5::OpenGroup(sweep, "raw");
  RawRecord raw;
  raw.source = source;
  raw.time_s = h5::ReadDoubles(r.get(), "time_s");
  raw.x_m = h5::ReadFloats(r.get(), "x_m");
  raw.y_m = h5::ReadFloats(r.get(), "y_m");
  if (h5::Exists(r.get(), "keyphasor_V")) {
    raw.reference = SpeedReference::kKeyphasor;
    raw.keyphasor_V = h5::ReadFloats(r.get(), "keyphasor_V");
  } else if (h5::Exists(r.get(), "speed_rpm")) {
    raw.reference = SpeedReference::kSpeedRpm;
    raw.speed_rpm = h5::ReadFloats(r.get(), "speed_rpm");
  } else {
    throw H5Failure("raw: neither keyphasor_V nor speed_rpm");
  }
  const std::size_t n = raw.time_s.size();
  const std::size_t nref =
      raw.reference == SpeedReference::kKeyphasor ? raw.keyphasor_V.size() : raw.speed_rpm.size();
  if (raw.x_m.size() != n || raw.y_m.size() != n || nref != n)
    throw H5Failure("raw: channels of unequal length");
  return raw;
}

Sweep ReadSweep(hid_t sweeps, const std::string& name, bool with_raw) {
  Sweep sw;
  SweepInfo& in = sw.info;
  in.name = name;
  Handle g = h5::OpenGroup(sweeps, name);
  const hid_t id = g.get();
  try {
    in.synthetic = h5::ReadAttrInt(id, "synthetic") != 0;
    in.clearance_m = h5::ReadAttrDouble(id, "clearance_m");
    const std::string dir = h5::ReadAttrString(id, "direction");
    if (!ParseDirection(dir, &in.direction))
      throw H5Failure("attribute 'direction' is '" + dir + "', not 'up' or 'down'");
    auto opt_double = [&](const char* a, double* v) { if (h5::HasAttr(id, a)) *v = h5::ReadAttrDouble(id, a); };
    auto opt_string = [&](const char* a, std::string* v) { if (h5::HasAttr(id, a)) *v = h5::ReadAttrString(id, a); };
    if (h5::HasAttr(id, "probe_angles_deg")) {
      const std::vector<double> a = h5::ReadAttrDoubles(id, "probe_angles_deg");
      if (a.size() != 2) throw H5Failure("attribute 'probe_angles_deg' must hold 2 angles");
      in.probe_angle_x_deg = a[0];
      in.probe_angle_y_deg = a[1];
    }
    opt_string("source_file", &in.source);
    opt_double("rig_m_kg", &in.rig_m_kg);
    opt_double("rig_c_kg_per_s", &in.rig_c_kg_per_s);
    opt_double("rig_k_N_per_m", &in.rig_k_N_per_m);
    opt_double("bin_rpm", &in.bin_rpm);
    if (h5::HasAttr(id, "samples_per_rev"))
      in.samples_per_rev = static_cast<int>(h5::ReadAttrInt(id, "samples_per_rev"));
    opt_string("slow_roll", &in.slow_roll);
    opt_double("noise_estimate_m", &in.noise_estimate_m);
    if (h5::HasAttr(id, "hold_settle_revs"))
      in.hold_settle_revs = static_cast<int>(h5::ReadAttrInt(id, "hold_settle_revs"));
    if (h5::Exists(id, "findings")) in.findings = h5::ReadStrings(id, "findings");

    if (h5::Exists(id, "synthesis")) {
      Handle s = h5::OpenGroup(id, "synthesis");
      for (const std::string& a : h5::AttrNames(s.get())) {
        switch (h5::KindOfAttr(s.get(), a)) {
          case h5::AttrKind::kFloat: in.synthesis.push_back({a, h5::ReadAttrDouble(s.get(), a)}); break;
          case h5::AttrKind::kInteger: in.synthesis.push_back({a, h5::ReadAttrInt(s.get(), a)}); break;
          case h5::AttrKind::kString: in.synthesis.push_back({a, h5::ReadAttrString(s.get(), a)}); break;
          default: break;
        }
      }
    }

    Handle red = h5::OpenGroup(id, "reduced");
    for (const std::string& col : h5::Children(red.get())) {
      ReducedColumn c;
      c.name = col;
      c.values = h5::ReadDoubles(red.get(), col);
      c.integer = h5::DatasetIsInteger(red.get(), col);
      Handle d(H5Dopen2(red.get(), col.c_str(), H5P_DEFAULT), H5Dclose);
      if (h5::HasAttr(d.get(), "unit")) c.unit = h5::ReadAttrString(d.get(), "unit");
      if (h5::HasAttr(d.get(), "description"))
        c.description = h5::ReadAttrString(d.get(), "description");
      if (!sw.reduced.columns.empty() && c.values.size() != sw.reduced.rows())
        throw H5Failure("reduced/" + col + " has " + std::to_string(c.values.size()) +
                        " rows, the other columns " + std::to_string(sw.reduced.rows()));
      sw.reduced.columns.push_back(std::move(c));
    }

    // Stores written before the full spectrum have none: left absent.
    if (h5::Exists(id, "full_spectrum")) sw.full_spectrum = ReadFullSpectrum(id, sw.reduced.rows());

    if (h5::Exists(id, "revolutions")) {
      Handle r = h5::OpenGroup(id, "revolutions");
      sw.revolution_start_s = h5::ReadDoubles(r.get(), "start_s");
      sw.revolution_used = h5::ReadBytes(r.get(), "used");
      if (sw.revolution_used.size() + 1 != sw.revolution_start_s.size())
        throw H5Failure("revolutions/used has " + std::to_string(sw.revolution_used.size()) +
                        " entries for " + std::to_string(sw.revolution_start_s.size()) + " start times");
      if (h5::Exists(r.get(), "angle_start_s")) {  // stores before the shaft-angle estimate lack it
        sw.angle_start_s = h5::ReadDoubles(r.get(), "angle_start_s");
        if (sw.angle_start_s.size() != sw.revolution_start_s.size())
          throw H5Failure("revolutions/angle_start_s has " + std::to_string(sw.angle_start_s.size()) +
                          " marks for " + std::to_string(sw.revolution_start_s.size()) + " start times");
        if (h5::Exists(r.get(), "angle_breaks_rev"))
          sw.angle_breaks_rev = h5::ReadDoubles(r.get(), "angle_breaks_rev");
        if (h5::HasAttr(r.get(), "angle_sample_interval_s"))
          sw.angle_sample_interval_s = h5::ReadAttrDouble(r.get(), "angle_sample_interval_s");
      }
    }
    if (h5::Exists(id, "raw")) {
      Handle r = h5::OpenGroup(id, "raw");
      sw.raw_samples = h5::DatasetLength(r.get(), "time_s");
      if (with_raw) sw.raw = ReadRawGroup(id, in.source);
    }
  } catch (const H5Failure& e) {
    throw H5Failure("/sweeps/" + name + ": " + e.what());
  }
  return sw;
}

template <typename F>
bool Guard(const std::string& path, std::string* error, F&& body) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());
  h5::Silence();
  try {
    body();
    return true;
  } catch (const std::exception& e) {
    h5::TakeMessage();
    *error = path + ": " + e.what();
    return false;
  }
}

// Guard, with the body probed in a child process first (see StoreReadOptions).
template <typename F>
bool IsolatedGuard(const std::string& path, const StoreReadOptions& o, std::string* error,
                   F&& body) {
  std::string why;
  if (!o.IsValid(&why)) {
    *error = path + ": " + why;
    return false;
  }
  if (o.isolate) {
    std::error_code ec;
    const auto bytes = fs::file_size(path, ec);
    // 60 s: a loaded machine (a study fitting records in parallel) once took over 10 s.
    const double limit = o.timeout_s > 0 ? o.timeout_s : 60.0 + (ec ? 0.0 : bytes / 1e7);
    const auto probe = [&] {
      h5::Silence();
      body();
    };
    // No other thread inside HDF5 while the child is forked (hdf5_lock.h).
    if (!ProbeInChild(probe, limit, &why, &Hdf5Lock())) {
      *error = path + ": " + why;
      return false;
    }
  }
  return Guard(path, error, body);
}

}  // namespace

bool StoreReadOptions::IsValid(std::string* why) const {
  if (!(timeout_s >= 0.0)) {
    *why = "read timeout must be >= 0 s";
    return false;
  }
  return true;
}

bool StoreOptions::IsValid(std::string* why) const {
  if (deflate_level < 0 || deflate_level > 9) {
    *why = "deflate level must be in 0..9";
    return false;
  }
  if (chunk_rows < 1) {
    *why = "chunk_rows must be at least 1";
    return false;
  }
  return true;
}

bool IsValidSweepName(const std::string& name, std::string* why) {
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    *why = "sweep name '" + name + "' is not usable (empty, '.', '..' or contains '/')";
    return false;
  }
  return true;
}

bool CheckStore(const std::string& path, std::string* error, const StoreReadOptions& o) {
  return IsolatedGuard(path, o, error, [&] { OpenStore(path); });
}

bool WriteStore(const std::string& path, const std::vector<Sweep>& sweeps,
                const StoreOptions& options, std::string* error) {
  return Guard(path, error, [&] {
    std::string why;
    if (!options.IsValid(&why)) throw H5Failure(why);
    TemporaryFile tmp(path);
    if (!tmp.Ready(&why)) throw H5Failure(why);
    {
      Handle f = CreateFile(tmp.path());
      bool synthetic = false;
      for (const Sweep& s : sweeps) synthetic = synthetic || s.info.synthetic;
      WriteRoot(f.get(), synthetic);
      Handle g = h5::CreateGroup(f.get(), "sweeps");
      for (const Sweep& s : sweeps) WriteSweep(g.get(), s, options);
      g.Close("closing /sweeps");
      f.Close("writing " + tmp.path());
    }
    if (std::string why; !tmp.Commit(&why)) throw H5Failure(why);
  });
}

bool AppendSweep(const std::string& path, const Sweep& sweep, const StoreOptions& options,
                 std::string* error) {
  OutputTarget target;
  if (!ResolveOutput(path, &target, error)) return false;
  if (target.kind != OutputKind::kFile) {
    *error = path + ": cannot append to standard output, a device or a FIFO (give a store file)";
    return false;
  }
  std::error_code ec;
  if (!fs::exists(path, ec)) return WriteStore(path, {sweep}, options, error);
  {
    // The whole existing file read first (in a child process): HDF5 must not meet a damaged
    // part of it for the first time while the copy is being modified.
    std::vector<Sweep> existing;
    if (!ReadStore(path, false, &existing, error)) return false;
  }
  return Guard(path, error, [&] {
    std::string why;
    if (!options.IsValid(&why)) throw H5Failure(why);
    {
      Handle f = OpenStore(path);
      Handle g = h5::OpenGroup(f.get(), "sweeps");
      if (h5::Exists(g.get(), sweep.info.name))
        throw H5Failure("a sweep named '" + sweep.info.name + "' exists already (use --name)");
    }
    TemporaryFile tmp(path);
    fs::copy_file(path, tmp.path(), fs::copy_options::overwrite_existing);
    {
      Handle f = OpenFile(tmp.path(), H5F_ACC_RDWR);
      Handle g = h5::OpenGroup(f.get(), "sweeps");
      WriteSweep(g.get(), sweep, options);
      g.Close("closing /sweeps");
      const bool synthetic = h5::ReadAttrInt(f.get(), "synthetic") != 0 || sweep.info.synthetic;
      h5::OverwriteAttr(f.get(), "synthetic", synthetic ? 1 : 0);
      f.Close("writing " + tmp.path());
    }
    if (std::string why; !tmp.Commit(&why)) throw H5Failure(why);
  });
}

bool ReadStore(const std::string& path, bool with_raw, std::vector<Sweep>* sweeps,
               std::string* error, const StoreReadOptions& o) {
  return IsolatedGuard(path, o, error, [&] {
    sweeps->clear();
    Handle f = OpenStore(path);
    Handle g = h5::OpenGroup(f.get(), "sweeps");
    for (const std::string& name : h5::Children(g.get()))
      sweeps->push_back(ReadSweep(g.get(), name, with_raw));
  });
}

bool ReadRaw(const std::string& path, const std::string& sweep_name, RawRecord* raw,
             std::string* error, const StoreReadOptions& o) {
  return IsolatedGuard(path, o, error, [&] {
    Handle f = OpenStore(path);
    Handle g = h5::OpenGroup(f.get(), "sweeps");
    if (!h5::Exists(g.get(), sweep_name)) throw H5Failure("no sweep named '" + sweep_name + "'");
    Handle s = h5::OpenGroup(g.get(), sweep_name);
    if (!h5::Exists(s.get(), "raw"))
      throw H5Failure("/sweeps/" + sweep_name + " has no raw channels (a simulated sweep?)");
    std::string source;
    if (h5::HasAttr(s.get(), "source_file")) source = h5::ReadAttrString(s.get(), "source_file");
    *raw = ReadRawGroup(s.get(), source);
  });
}

}  // namespace rubid
