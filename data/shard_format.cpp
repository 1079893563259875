#include "data/shard_format.h"

#include <algorithm>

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

namespace {

H5::DSetCreatPropList chunked_1d(hsize_t n) {
  H5::DSetCreatPropList p;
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

H5::StrType vlen_str() {
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  return t;
}

}  // namespace

void write_strings(H5::Group& parent, const std::string& name, const std::vector<std::string>& v) {
  const hsize_t n = v.size();
  H5::DataSpace space(1, &n);
  const H5::StrType t = vlen_str();
  H5::DataSet ds = parent.createDataSet(name, t, space, chunked_1d(n));
  std::vector<const char*> ptrs;
  ptrs.reserve(v.size());
  for (const auto& s : v) ptrs.push_back(s.c_str());
  if (n > 0) ds.write(ptrs.data(), t);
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
  const H5::StrType t = vlen_str();
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  const char* p = value.c_str();
  a.write(t, &p);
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
  const H5::StrType t = vlen_str();
  std::vector<char*> buf(count, nullptr);
  ds.read(buf.data(), t, mem, file);
  out.reserve(count);
  for (char* s : buf) out.emplace_back(s != nullptr ? s : "");
  H5Dvlen_reclaim(t.getId(), mem.getId(), H5P_DEFAULT, buf.data());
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
  std::string s;
  a.read(a.getStrType(), s);
  return s;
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
