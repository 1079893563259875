#include "data/shard_format.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/error.h"
#include "common/exit_guard.h"

namespace motif::data {

const char* const kPairStringFields[6] = {"task", "motion", "category", "agent", "demo_id", "split"};

namespace h5 {

std::recursive_mutex& mutex() {
  static std::recursive_mutex m;
  return m;
}

void quiet() {
  static std::once_flag once;
  std::call_once(once, [] { H5::Exception::dontPrint(); });
}

std::string close_in_order(H5::DataSet& dataset, std::unique_ptr<H5::H5File>& file) {
  std::string error;
  try {
    dataset.close();
  } catch (const H5::Exception& e) {
    error = e.getDetailMsg();
  }
  if (!file) return error;
  try {
    file->close();
    file.reset();
  } catch (const H5::Exception& e) {
    if (error.empty()) error = e.getDetailMsg();
    (void)file.release();  // see the header: a second close would crash in HDF5
    request_fast_exit();   // and so would the library's shutdown (common/exit_guard.h)
  }
  return error;
}

H5::DSetCreatPropList untimed_dataset() {
  H5::DSetCreatPropList p;
  H5Pset_obj_track_times(p.getId(), false);
  return p;
}

H5::Group create_group(H5::Group& parent, const std::string& name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t id = H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0) throw H5::GroupIException("create_group", "cannot create group " + name);
  H5Gclose(id);
  return parent.openGroup(name);
}

namespace {

H5::DSetCreatPropList chunked_1d(hsize_t n) {
  H5::DSetCreatPropList p = untimed_dataset();
  const hsize_t chunk = std::clamp<hsize_t>(n, 1, 8192);
  p.setChunk(1, &chunk);
  p.setDeflate(4);
  return p;
}

template <typename T>
void write_numeric(H5::Group& parent, const std::string& name, const std::vector<T>& v,
                   const H5::PredType& file_type, const H5::PredType& mem_type) {
  const hsize_t n = v.size();
  H5::DataSpace space(1, &n);
  H5::DataSet ds = parent.createDataSet(name, file_type, space, chunked_1d(n));
  if (n > 0) ds.write(v.data(), mem_type);
}

template <typename T>
std::vector<T> read_numeric(const H5::DataSet& ds, hsize_t begin, hsize_t count,
                            const H5::PredType& mem_type) {
  std::vector<T> out(count);
  if (count == 0) return out;
  H5::DataSpace file = ds.getSpace();
  file.selectHyperslab(H5S_SELECT_SET, &count, &begin);
  H5::DataSpace mem(1, &count);
  ds.read(out.data(), mem_type, mem, file);
  return out;
}

// Schema v3 stores fixed-length strings only: variable-length ones live in HDF5's global heap,
// which HDF5 1.10 decodes without bounds checks, so a damaged shard could overflow a buffer
// (fuzzing found it: docs/outputs.md). Strings are NUL-padded to the longest in the dataset.
H5::StrType fixed_str(size_t bytes) {
  H5::StrType t(H5::PredType::C_S1, std::max<size_t>(bytes, 1));
  t.setStrpad(H5T_STR_NULLPAD);
  t.setCset(H5T_CSET_UTF8);
  return t;
}

void check_storable(const std::string& s, const std::string& name) {
  if (s.size() > kMaxStoredStringBytes) {
    throw DataError(fmt::format("{}: a string of {} bytes, more than the {} a shard stores", name, s.size(),
                                kMaxStoredStringBytes));
  }
  if (s.find('\0') != std::string::npos) {
    throw DataError(fmt::format("{}: a string with a NUL byte (\"{}\")", name, s.substr(0, s.find('\0'))));
  }
}

}  // namespace

H5::StrType fixed_string_type(const H5::AbstractDs& object, const char* what) {
  if (object.getTypeClass() != H5T_STRING) throw H5::DataTypeIException(what, "expected a string type");
  H5::StrType t = object.getStrType();
  if (t.isVariableStr()) {
    throw H5::DataTypeIException(what, "variable-length strings (shards before schema_version 3), which this "
                                       "build does not read; rebuild the shards with `motif build-shards`");
  }
  if (t.getSize() > kMaxStoredStringBytes) {
    throw H5::DataTypeIException(what, fmt::format("strings of {} bytes, more than the {} a shard stores",
                                                   t.getSize(), kMaxStoredStringBytes));
  }
  return t;
}

namespace {

std::string from_fixed(const char* p, size_t size) {
  size_t n = 0;
  while (n < size && p[n] != '\0') ++n;
  return std::string(p, n);
}

}  // namespace

void write_strings(H5::Group& parent, const std::string& name, const std::vector<std::string>& v) {
  size_t width = 1;
  for (const auto& s : v) {
    check_storable(s, name);
    width = std::max(width, s.size());
  }
  const hsize_t n = v.size();
  H5::DataSpace space(1, &n);
  const H5::StrType t = fixed_str(width);
  H5::DataSet ds = parent.createDataSet(name, t, space, chunked_1d(n));
  std::vector<char> buf(v.size() * width, '\0');
  for (size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + i * width);
  if (n > 0) ds.write(buf.data(), t);
}

void write_int64(H5::Group& p, const std::string& n, const std::vector<int64_t>& v) {
  write_numeric(p, n, v, H5::PredType::STD_I64LE, H5::PredType::NATIVE_INT64);
}
void write_uint8(H5::Group& p, const std::string& n, const std::vector<uint8_t>& v) {
  write_numeric(p, n, v, H5::PredType::STD_U8LE, H5::PredType::NATIVE_UINT8);
}
void write_float(H5::Group& p, const std::string& n, const std::vector<float>& v) {
  write_numeric(p, n, v, H5::PredType::IEEE_F32LE, H5::PredType::NATIVE_FLOAT);
}

void write_attr(H5::H5Object& obj, const std::string& name, const std::string& value) {
  check_storable(value, name);
  const H5::StrType t = fixed_str(value.size());
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  std::vector<char> buf(std::max<size_t>(value.size(), 1), '\0');
  std::copy(value.begin(), value.end(), buf.begin());
  a.write(t, buf.data());
}

void write_attr(H5::H5Object& obj, const std::string& name, int64_t value) {
  H5::Attribute a = obj.createAttribute(name, H5::PredType::STD_I64LE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_INT64, &value);
}

std::vector<std::string> read_strings(const H5::DataSet& ds, hsize_t begin, hsize_t count) {
  std::vector<std::string> out;
  if (count == 0) return out;
  H5::DataSpace file = ds.getSpace();
  file.selectHyperslab(H5S_SELECT_SET, &count, &begin);
  H5::DataSpace mem(1, &count);
  const H5::StrType t = fixed_string_type(ds, "read_strings");
  const size_t width = t.getSize();
  std::vector<char> buf(count * width);
  ds.read(buf.data(), t, mem, file);
  out.reserve(count);
  for (hsize_t i = 0; i < count; ++i) out.push_back(from_fixed(buf.data() + i * width, width));
  return out;
}

std::vector<int64_t> read_int64(const H5::DataSet& ds, hsize_t b, hsize_t c) {
  return read_numeric<int64_t>(ds, b, c, H5::PredType::NATIVE_INT64);
}
std::vector<uint8_t> read_uint8(const H5::DataSet& ds, hsize_t b, hsize_t c) {
  return read_numeric<uint8_t>(ds, b, c, H5::PredType::NATIVE_UINT8);
}
std::vector<float> read_float(const H5::DataSet& ds, hsize_t b, hsize_t c) {
  return read_numeric<float>(ds, b, c, H5::PredType::NATIVE_FLOAT);
}

std::string read_string_attr(const H5::H5Object& obj, const std::string& name) {
  H5::Attribute a = obj.openAttribute(name);
  const H5::StrType t = fixed_string_type(a, "read_string_attr");
  if (a.getSpace().getSimpleExtentNpoints() != 1) throw H5::AttributeIException("read_string_attr", "expected one string");
  std::vector<char> buf(t.getSize());
  a.read(t, buf.data());
  return from_fixed(buf.data(), buf.size());
}

int64_t read_int_attr(const H5::H5Object& obj, const std::string& name) {
  H5::Attribute a = obj.openAttribute(name);
  int64_t v = 0;
  a.read(H5::PredType::NATIVE_INT64, &v);
  return v;
}

void write_root_attrs(H5::H5File& f, const ShardHeader& header, int64_t num_images, int64_t num_pairs) {
  write_attr(f, "schema_version", static_cast<int64_t>(kShardSchemaVersion));
  write_attr(f, "representation", header.representation);
  write_attr(f, "image_size", static_cast<int64_t>(header.image_size));
  write_attr(f, "negatives", static_cast<int64_t>(header.negatives));
  write_attr(f, "text_similarity", header.text_similarity);
  write_attr(f, "created_by", header.created_by);
  write_attr(f, "num_images", num_images);
  write_attr(f, "num_pairs", num_pairs);
}

hsize_t length_1d(const H5::DataSet& ds, const std::string& what) {
  H5::DataSpace s = ds.getSpace();
  if (s.getSimpleExtentNdims() != 1) {
    throw DataError(fmt::format("{}: expected a 1-D dataset, got {} dimensions", what,
                                s.getSimpleExtentNdims()));
  }
  hsize_t n = 0;
  s.getSimpleExtentDims(&n);
  return n;
}

}  // namespace h5
}  // namespace motif::data
