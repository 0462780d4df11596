// Small helpers over the HDF5 C API for the measurement store (private to src/measurements):
// owning handles, attributes and 1-D datasets of numbers and strings. Failures throw H5Failure
// with HDF5's innermost message attached; the store's API turns that into an error string.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rubid::h5 {

struct H5Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Switches off HDF5's printing of its error stack (idempotent).
void Silence();
// The innermost message on HDF5's error stack ("" if none), and clears the stack.
std::string TakeMessage();
// Throws H5Failure("what: <HDF5 message>").
[[noreturn]] void Fail(const std::string& what);

// An owned hid_t, closed with the function matching its kind.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void Reset();
  // Closes now and throws if HDF5 reports an error (matters for files: the final flush).
  void Close(const std::string& what);

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Groups are created with link and attribute creation order tracked, so readers list them in
// writing order.
Handle CreateGroup(hid_t parent, const std::string& name);
Handle OpenGroup(hid_t parent, const std::string& name);  // throws if missing
bool Exists(hid_t parent, const std::string& name);
// Children of a group, in creation order when tracked, else by name.
std::vector<std::string> Children(hid_t group);

void WriteAttr(hid_t obj, const std::string& name, double v);
void WriteAttr(hid_t obj, const std::string& name, std::int64_t v);
void WriteAttr(hid_t obj, const std::string& name, int v);
void WriteAttr(hid_t obj, const std::string& name, const std::string& v);
void WriteAttr(hid_t obj, const std::string& name, const std::vector<double>& v);
void OverwriteAttr(hid_t obj, const std::string& name, int v);

bool HasAttr(hid_t obj, const std::string& name);
enum class AttrKind { kFloat, kInteger, kString, kOther };
AttrKind KindOfAttr(hid_t obj, const std::string& name);
std::vector<std::string> AttrNames(hid_t obj);
double ReadAttrDouble(hid_t obj, const std::string& name);
std::int64_t ReadAttrInt(hid_t obj, const std::string& name);
std::string ReadAttrString(hid_t obj, const std::string& name);
std::vector<double> ReadAttrDoubles(hid_t obj, const std::string& name);

// 1-D datasets. Chunked and compressed when deflate_level > 0 and there is data.
struct Compression {
  int deflate_level = 0;
  std::size_t chunk = 0;
};
void WriteDoubles(hid_t parent, const std::string& name, const std::vector<double>& v,
                  const Compression& c);
void WriteFloats(hid_t parent, const std::string& name, const std::vector<float>& v,
                 const Compression& c);
void WriteInts(hid_t parent, const std::string& name, const std::vector<double>& v);
void WriteBytes(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& v);
void WriteStrings(hid_t parent, const std::string& name, const std::vector<std::string>& v);
// A rows x cols dataset of doubles, v row-major (v.size() == rows * cols).
void WriteDoubles2D(hid_t parent, const std::string& name, const std::vector<double>& v,
                    std::size_t rows, std::size_t cols);

std::size_t DatasetLength(hid_t parent, const std::string& name);  // throws unless 1-D
bool DatasetIsInteger(hid_t parent, const std::string& name);
std::vector<double> ReadDoubles(hid_t parent, const std::string& name);
std::vector<float> ReadFloats(hid_t parent, const std::string& name);
std::vector<std::uint8_t> ReadBytes(hid_t parent, const std::string& name);
std::vector<std::string> ReadStrings(hid_t parent, const std::string& name);

}  // namespace rubid::h5
