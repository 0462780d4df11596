#include "hdf5_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace rubid::h5 {
namespace {

herr_t Innermost(unsigned, const H5E_error2_t* e, void* data) {
  // Walking downward from the API call, the last record is the innermost, most specific one.
  if (e->desc && *e->desc) *static_cast<std::string*>(data) = e->desc;
  return 0;
}

Handle Check(hid_t id, herr_t (*close)(hid_t), const std::string& what) {
  if (id < 0) Fail(what);
  return Handle(id, close);
}

void CheckStatus(herr_t status, const std::string& what) {
  if (status < 0) Fail(what);
}

// Variable-length strings; written as UTF-8, read in whatever character set the file has
// (HDF5 does not convert between ASCII and UTF-8).
Handle StringType(H5T_cset_t cset = H5T_CSET_UTF8) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), cset);
  return t;
}

Handle Space1D(std::size_t n) {
  const hsize_t dims[1] = {n};
  return Check(H5Screate_simple(1, dims, nullptr), H5Sclose, "dataspace");
}

void WriteScalarAttr(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type,
                     const void* data) {
  Handle space = Check(H5Screate(H5S_SCALAR), H5Sclose, "dataspace");
  Handle a = Check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose, "attribute " + name);
  CheckStatus(H5Awrite(a.get(), mem_type, data), "attribute " + name);
}

template <typename T>
void WriteNumbers(hid_t parent, const std::string& name, const std::vector<T>& v,
                  hid_t file_type, hid_t mem_type, const Compression& c) {
  Handle space = Space1D(v.size());
  Handle dcpl = Check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "property list");
  if (c.deflate_level > 0 && !v.empty()) {
    const hsize_t chunk[1] = {std::max<hsize_t>(1, std::min<hsize_t>(c.chunk, v.size()))};
    CheckStatus(H5Pset_chunk(dcpl.get(), 1, chunk), "chunking " + name);
    CheckStatus(H5Pset_shuffle(dcpl.get()), "shuffle filter " + name);
    CheckStatus(H5Pset_deflate(dcpl.get(), c.deflate_level), "deflate filter " + name);
  }
  Handle d = Check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                              dcpl.get(), H5P_DEFAULT),
                   H5Dclose, "dataset " + name);
  if (!v.empty())
    CheckStatus(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
                "writing dataset " + name);
}

// A damaged file can claim any length for a dataset; the values must fit in what the file stores
// for it (compressed: at most ~1000 x smaller, deflate's limit), or nothing is allocated.
void CheckStoredSize(hid_t dataset, std::size_t n, const std::string& name) {
  Handle t = Check(H5Dget_type(dataset), H5Tclose, "dataset type " + name);
  const double need = static_cast<double>(n) * static_cast<double>(H5Tget_size(t.get()));
  const double have = static_cast<double>(H5Dget_storage_size(dataset));
  if (need > 1100.0 * have + 65536.0) {
    throw H5Failure("dataset '" + name + "' claims " + std::to_string(n) + " values (" +
                    std::to_string(static_cast<long long>(need)) + " bytes) but the file holds " +
                    std::to_string(static_cast<long long>(have)) + " bytes of it: damaged");
  }
}

template <typename T>
std::vector<T> ReadNumbers(hid_t parent, const std::string& name, hid_t mem_type) {
  const std::size_t n = DatasetLength(parent, name);
  Handle d = Check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "dataset " + name);
  CheckStoredSize(d.get(), n, name);
  std::vector<T> v(n);
  if (n > 0)
    CheckStatus(H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
                "reading dataset " + name);
  return v;
}

}  // namespace

void Silence() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string TakeMessage() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, Innermost, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg;
}

void Fail(const std::string& what) {
  const std::string msg = TakeMessage();
  throw H5Failure(msg.empty() ? what : what + ": " + msg);
}

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    Reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

void Handle::Reset() {
  if (id_ >= 0 && close_) close_(id_);
  id_ = -1;
}

void Handle::Close(const std::string& what) {
  if (id_ < 0) return;
  const herr_t status = close_(id_);
  id_ = -1;
  CheckStatus(status, what);
}

Handle CreateGroup(hid_t parent, const std::string& name) {
  Handle gcpl = Check(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "property list");
  H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  return Check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
               "creating group " + name);
}

Handle OpenGroup(hid_t parent, const std::string& name) {
  if (!Exists(parent, name)) throw H5Failure("missing group '" + name + "'");
  return Check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, "group " + name);
}

bool Exists(hid_t parent, const std::string& name) {
  const htri_t e = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
  if (e < 0) Fail("looking up " + name);
  return e > 0;
}

std::vector<std::string> Children(hid_t group) {
  H5G_info_t info;
  CheckStatus(H5Gget_info(group, &info), "group info");
  Handle gcpl = Check(H5Gget_create_plist(group), H5Pclose, "group property list");
  unsigned order = 0;
  H5Pget_link_creation_order(gcpl.get(), &order);
  const H5_index_t index = (order & H5P_CRT_ORDER_INDEXED) ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) Fail("listing group");
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, name.data(), len + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

void WriteAttr(hid_t obj, const std::string& name, double v) {
  WriteScalarAttr(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}
void WriteAttr(hid_t obj, const std::string& name, std::int64_t v) {
  WriteScalarAttr(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v);
}
void WriteAttr(hid_t obj, const std::string& name, int v) {
  WriteScalarAttr(obj, name, H5T_STD_I32LE, H5T_NATIVE_INT, &v);
}
void WriteAttr(hid_t obj, const std::string& name, const std::string& v) {
  Handle t = StringType();
  const char* p = v.c_str();
  WriteScalarAttr(obj, name, t.get(), t.get(), &p);
}
void WriteAttr(hid_t obj, const std::string& name, const std::vector<double>& v) {
  Handle space = Space1D(v.size());
  Handle a = Check(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                              H5P_DEFAULT),
                   H5Aclose, "attribute " + name);
  CheckStatus(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, v.data()), "attribute " + name);
}

void OverwriteAttr(hid_t obj, const std::string& name, int v) {
  if (HasAttr(obj, name)) CheckStatus(H5Adelete(obj, name.c_str()), "attribute " + name);
  WriteAttr(obj, name, v);
}

bool HasAttr(hid_t obj, const std::string& name) {
  const htri_t e = H5Aexists(obj, name.c_str());
  if (e < 0) Fail("attribute " + name);
  return e > 0;
}

AttrKind KindOfAttr(hid_t obj, const std::string& name) {
  Handle a = Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "attribute " + name);
  Handle t = Check(H5Aget_type(a.get()), H5Tclose, "attribute type " + name);
  switch (H5Tget_class(t.get())) {
    case H5T_FLOAT: return AttrKind::kFloat;
    case H5T_INTEGER: return AttrKind::kInteger;
    case H5T_STRING: return AttrKind::kString;
    default: return AttrKind::kOther;
  }
}

std::vector<std::string> AttrNames(hid_t obj) {
  std::vector<std::string> names;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  // In writing order where the group tracks it, else by name.
  H5_index_t index = H5_INDEX_NAME;
  if (H5Iget_type(obj) == H5I_GROUP) {
    Handle gcpl = Check(H5Gget_create_plist(obj), H5Pclose, "group property list");
    unsigned order = 0;
    H5Pget_attr_creation_order(gcpl.get(), &order);
    if (order & H5P_CRT_ORDER_INDEXED) index = H5_INDEX_CRT_ORDER;
  }
  hsize_t idx = 0;
  CheckStatus(H5Aiterate2(obj, index, H5_ITER_INC, &idx, collect, &names), "attributes");
  return names;
}

double ReadAttrDouble(hid_t obj, const std::string& name) {
  if (!HasAttr(obj, name)) throw H5Failure("missing attribute '" + name + "'");
  const AttrKind k = KindOfAttr(obj, name);
  if (k != AttrKind::kFloat && k != AttrKind::kInteger)
    throw H5Failure("attribute '" + name + "' is not a number");
  Handle a = Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "attribute " + name);
  Handle s = Check(H5Aget_space(a.get()), H5Sclose, "attribute " + name);
  if (H5Sget_simple_extent_npoints(s.get()) != 1)
    throw H5Failure("attribute '" + name + "' is not a single number");
  double v = 0.0;
  CheckStatus(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v), "attribute " + name);
  return v;
}

std::int64_t ReadAttrInt(hid_t obj, const std::string& name) {
  if (!HasAttr(obj, name)) throw H5Failure("missing attribute '" + name + "'");
  if (KindOfAttr(obj, name) != AttrKind::kInteger)
    throw H5Failure("attribute '" + name + "' is not an integer");
  Handle a = Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "attribute " + name);
  std::int64_t v = 0;
  CheckStatus(H5Aread(a.get(), H5T_NATIVE_INT64, &v), "attribute " + name);
  return v;
}

std::string ReadAttrString(hid_t obj, const std::string& name) {
  if (!HasAttr(obj, name)) throw H5Failure("missing attribute '" + name + "'");
  if (KindOfAttr(obj, name) != AttrKind::kString)
    throw H5Failure("attribute '" + name + "' is not a string");
  Handle a = Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "attribute " + name);
  Handle ft = Check(H5Aget_type(a.get()), H5Tclose, "attribute type " + name);
  if (H5Tis_variable_str(ft.get()) > 0) {
    Handle t = StringType(H5Tget_cset(ft.get()));
    char* p = nullptr;
    CheckStatus(H5Aread(a.get(), t.get(), &p), "attribute " + name);
    std::string v = p ? p : "";
    H5free_memory(p);
    return v;
  }
  // Fixed-length (as some writers, e.g. h5py with numpy bytes, make them).
  const std::size_t size = H5Tget_size(ft.get());
  std::string v(size, '\0');
  Handle t = Check(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  H5Tset_size(t.get(), size);
  H5Tset_cset(t.get(), H5Tget_cset(ft.get()));
  CheckStatus(H5Aread(a.get(), t.get(), v.data()), "attribute " + name);
  v.resize(std::strlen(v.c_str()));
  return v;
}

std::vector<double> ReadAttrDoubles(hid_t obj, const std::string& name) {
  if (!HasAttr(obj, name)) throw H5Failure("missing attribute '" + name + "'");
  Handle a = Check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "attribute " + name);
  Handle s = Check(H5Aget_space(a.get()), H5Sclose, "attribute " + name);
  const hssize_t n = H5Sget_simple_extent_npoints(s.get());
  // The values are stored with the attribute: a count they cannot fill is damage.
  Handle t = Check(H5Aget_type(a.get()), H5Tclose, "attribute type " + name);
  const double need = static_cast<double>(n) * static_cast<double>(H5Tget_size(t.get()));
  if (n < 0 || need > static_cast<double>(H5Aget_storage_size(a.get())))
    throw H5Failure("attribute '" + name + "' claims " + std::to_string(n) +
                    " values but stores " + std::to_string(H5Aget_storage_size(a.get())) +
                    " bytes: damaged");
  std::vector<double> v(static_cast<std::size_t>(n));
  if (!v.empty()) CheckStatus(H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()), "attribute " + name);
  return v;
}

void WriteDoubles(hid_t parent, const std::string& name, const std::vector<double>& v,
                  const Compression& c) {
  WriteNumbers(parent, name, v, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, c);
}
void WriteFloats(hid_t parent, const std::string& name, const std::vector<float>& v,
                 const Compression& c) {
  WriteNumbers(parent, name, v, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, c);
}
void WriteInts(hid_t parent, const std::string& name, const std::vector<double>& v) {
  std::vector<std::int32_t> i(v.size());
  std::transform(v.begin(), v.end(), i.begin(),
                 [](double x) { return static_cast<std::int32_t>(std::lround(x)); });
  WriteNumbers(parent, name, i, H5T_STD_I32LE, H5T_NATIVE_INT32, Compression{});
}
void WriteBytes(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& v) {
  WriteNumbers(parent, name, v, H5T_STD_U8LE, H5T_NATIVE_UINT8, Compression{});
}
void WriteDoubles2D(hid_t parent, const std::string& name, const std::vector<double>& v,
                    std::size_t rows, std::size_t cols) {
  if (v.size() != rows * cols) throw H5Failure("dataset " + name + ": " + std::to_string(v.size()) +
                                               " values for " + std::to_string(rows) + " x " +
                                               std::to_string(cols));
  const hsize_t dims[2] = {rows, cols};
  Handle space = Check(H5Screate_simple(2, dims, nullptr), H5Sclose, "dataspace " + name);
  Handle d = Check(H5Dcreate2(parent, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                              H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose, "dataset " + name);
  if (!v.empty())
    CheckStatus(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
                "writing dataset " + name);
}
void WriteStrings(hid_t parent, const std::string& name, const std::vector<std::string>& v) {
  Handle t = StringType();
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  Handle space = Space1D(v.size());
  Handle d = Check(H5Dcreate2(parent, name.c_str(), t.get(), space.get(), H5P_DEFAULT,
                              H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose, "dataset " + name);
  if (!p.empty())
    CheckStatus(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()),
                "writing dataset " + name);
}

std::size_t DatasetLength(hid_t parent, const std::string& name) {
  if (!Exists(parent, name)) throw H5Failure("missing dataset '" + name + "'");
  Handle d = Check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "dataset " + name);
  Handle s = Check(H5Dget_space(d.get()), H5Sclose, "dataset " + name);
  if (H5Sget_simple_extent_ndims(s.get()) != 1)
    throw H5Failure("dataset '" + name + "' is not one-dimensional");
  hsize_t dims[1] = {0};
  H5Sget_simple_extent_dims(s.get(), dims, nullptr);
  return static_cast<std::size_t>(dims[0]);
}

bool DatasetIsInteger(hid_t parent, const std::string& name) {
  Handle d = Check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "dataset " + name);
  Handle t = Check(H5Dget_type(d.get()), H5Tclose, "dataset type " + name);
  return H5Tget_class(t.get()) == H5T_INTEGER;
}

std::vector<double> ReadDoubles(hid_t parent, const std::string& name) {
  return ReadNumbers<double>(parent, name, H5T_NATIVE_DOUBLE);
}
std::vector<float> ReadFloats(hid_t parent, const std::string& name) {
  return ReadNumbers<float>(parent, name, H5T_NATIVE_FLOAT);
}
std::vector<std::uint8_t> ReadBytes(hid_t parent, const std::string& name) {
  return ReadNumbers<std::uint8_t>(parent, name, H5T_NATIVE_UINT8);
}

std::vector<std::string> ReadStrings(hid_t parent, const std::string& name) {
  const std::size_t n = DatasetLength(parent, name);
  Handle d = Check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, "dataset " + name);
  Handle ft = Check(H5Dget_type(d.get()), H5Tclose, "dataset type " + name);
  if (H5Tget_class(ft.get()) != H5T_STRING || H5Tis_variable_str(ft.get()) <= 0)
    throw H5Failure("dataset '" + name + "' is not a list of variable-length strings");
  CheckStoredSize(d.get(), n, name);
  std::vector<char*> p(n, nullptr);
  Handle t = StringType(H5Tget_cset(ft.get()));
  if (n > 0)
    CheckStatus(H5Dread(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()),
                "reading dataset " + name);
  std::vector<std::string> v;
  for (char* s : p) {
    v.emplace_back(s ? s : "");
    H5free_memory(s);
  }
  return v;
}

}  // namespace rubid::h5
