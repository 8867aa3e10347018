// Decoding the data of a checked PCD header (see pcd_body.h for why the loader does this itself).
// Layouts follow PCL's PCD v0.7 format: ascii (one point per line, values in field order),
// binary (points back to back, header.point_size bytes each) and binary_compressed (a 4-byte
// compressed size, a 4-byte uncompressed size, then one LZF block holding the fields one after
// another, every point's value of field 0, then of field 1, ...), as pcl::PCDWriter writes them.
#include "reader_common.h"
#include "pcd_body.h"

#include "ascii_number.h"
#include "fresh_memory.h"

#include "lzf.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

namespace gantrycal::filters::detail {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, const std::string& what) { detail::failLoading(file, what); }

std::size_t typeSize(PcdType t) {
  switch (t) {
    case PcdType::i8: case PcdType::u8: return 1;
    case PcdType::i16: case PcdType::u16: return 2;
    case PcdType::i32: case PcdType::u32: case PcdType::f32: return 4;
    case PcdType::i64: case PcdType::u64: case PcdType::f64: return 8;
  }
  return 0;
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

/// Parses one ascii token as `type` into `out` (typeSize(type) bytes); false when it is not a
/// number of that type.
bool parseToken(std::string_view token, PcdType type, std::uint8_t* out) {
  switch (type) {
    case PcdType::i8: return detail::parseNumber<std::int8_t>(token, out);
    case PcdType::u8: return detail::parseNumber<std::uint8_t>(token, out);
    case PcdType::i16: return detail::parseNumber<std::int16_t>(token, out);
    case PcdType::u16: return detail::parseNumber<std::uint16_t>(token, out);
    case PcdType::i32: return detail::parseNumber<std::int32_t>(token, out);
    case PcdType::u32: return detail::parseNumber<std::uint32_t>(token, out);
    case PcdType::i64: return detail::parseNumber<std::int64_t>(token, out);
    case PcdType::u64: return detail::parseNumber<std::uint64_t>(token, out);
    case PcdType::f32: return detail::parseNumber<float>(token, out);
    case PcdType::f64: return detail::parseNumber<double>(token, out);
  }
  return false;
}

}  // namespace

PcdType pcdType(const PcdHeader::Field& f) {
  if (f.type == 'F') return f.size == 8 ? PcdType::f64 : PcdType::f32;
  const bool u = f.type == 'U';
  switch (f.size) {
    case 1: return u ? PcdType::u8 : PcdType::i8;
    case 2: return u ? PcdType::u16 : PcdType::i16;
    case 4: return u ? PcdType::u32 : PcdType::i32;
    default: return u ? PcdType::u64 : PcdType::i64;
  }
}

const char* typeName(PcdType t) {
  switch (t) {
    case PcdType::i8: return "int8";
    case PcdType::u8: return "uint8";
    case PcdType::i16: return "int16";
    case PcdType::u16: return "uint16";
    case PcdType::i32: return "int32";
    case PcdType::u32: return "uint32";
    case PcdType::i64: return "int64";
    case PcdType::u64: return "uint64";
    case PcdType::f32: return "float";
    case PcdType::f64: return "double";
  }
  return "unknown";
}

double FieldView::at(std::size_t i) const {
  const std::uint8_t* p = base + i * stride;
  switch (type) {
    case PcdType::i8: return load<std::int8_t>(p);
    case PcdType::u8: return *p;
    case PcdType::i16: return load<std::int16_t>(p);
    case PcdType::u16: return load<std::uint16_t>(p);
    case PcdType::i32: return load<std::int32_t>(p);
    case PcdType::u32: return load<std::uint32_t>(p);
    case PcdType::i64: return static_cast<double>(load<std::int64_t>(p));
    case PcdType::u64: return static_cast<double>(load<std::uint64_t>(p));
    case PcdType::f32: return load<float>(p);
    case PcdType::f64: return load<double>(p);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

PcdBody::PcdBody(const fs::path& file, const PcdHeader& header) : header_(header) {
  // readPcdHeader guarantees: points = width * height, point_size <= 64 KiB, and that the file
  // holds the data the header claims (binary, compressed) or at least 2 characters per value.
  const std::size_t n = static_cast<std::size_t>(header.points);
  const std::size_t bytes = n * header.point_size;
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, std::string("cannot open: ") + std::strerror(errno));
  in.seekg(static_cast<std::streamoff>(header.data_offset));
  bool by_field = false;

  if (header.data == "binary") {
    data_.reset(new std::uint8_t[bytes]);
    adviseHugePages(data_.get(), bytes);
    if (!in.read(reinterpret_cast<char*>(data_.get()), static_cast<std::streamsize>(bytes))) {
      fail(file, "truncated: the data ends before its " + std::to_string(n) + " points; copy the capture again");
    }
  } else if (header.data == "binary_compressed") {
    std::uint32_t sizes[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sizes), sizeof(sizes));
    // Not zero-filled (a std::vector would be): read() writes every byte or the load fails.
    const std::unique_ptr<char[]> packed(new char[std::max<std::size_t>(1, sizes[0])]);
    adviseHugePages(packed.get(), sizes[0]);  // read() faults it in: 2 MiB at a time, not 4 KiB
    if (!in || !in.read(packed.get(), static_cast<std::streamsize>(sizes[0]))) {
      fail(file, "truncated: the compressed block ends early; copy the capture again");
    }
    data_.reset(new std::uint8_t[bytes]);
    adviseHugePages(data_.get(), bytes);
    const std::size_t got = bytes == 0 ? 0
                                       : lzfDecompress(reinterpret_cast<const std::uint8_t*>(packed.get()), sizes[0],
                                                       data_.get(), bytes);
    if (got != bytes) {
      fail(file, "corrupt: the compressed block does not unpack to the " + std::to_string(bytes) +
                     " bytes its header announces; copy the capture again, or export it again from the sensor's software");
    }
    by_field = true;
  } else {  // ascii: one point per line, every element of every field in order
    std::size_t elements = 0;
    for (const auto& f : header.fields) elements += static_cast<std::size_t>(f.count);
    data_.reset(new std::uint8_t[bytes]);
    adviseHugePages(data_.get(), bytes);
    std::string line;
    std::size_t point = 0, line_no = 0;
    std::vector<std::string_view> tokens;
    tokens.reserve(elements + 1);
    while (std::getline(in, line)) {
      ++line_no;
      tokens.clear();
      for (std::size_t i = 0; i < line.size();) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
        if (i > start) tokens.emplace_back(line.data() + start, i - start);
        if (tokens.size() > elements) break;
      }
      if (tokens.empty()) continue;  // blank lines are allowed, as in PCL's reader
      const std::string where = "corrupt: data line " + std::to_string(line_no) + " (point " + std::to_string(point) + ")";
      if (point == n) fail(file, where + " is beyond the " + std::to_string(n) + " points of its header; copy the capture again");
      if (tokens.size() != elements) {
        fail(file, where + " has " + (tokens.size() > elements ? "more than " : "") + std::to_string(tokens.size()) +
                       " values but the header's fields need " + std::to_string(elements) + "; copy the capture again");
      }
      std::uint8_t* out = data_.get() + point * header.point_size;
      std::size_t t = 0;
      for (const auto& f : header.fields) {
        const PcdType type = pcdType(f);
        for (int c = 0; c < f.count; ++c, ++t) {
          if (!parseToken(tokens[t], type, out + f.offset + static_cast<std::size_t>(c) * typeSize(type))) {
            fail(file, where + ": '" + std::string(tokens[t].substr(0, 40)) + "' is not a " + typeName(type) +
                           " value for field '" + f.name + "'; copy the capture again");
          }
        }
      }
      ++point;
    }
    if (point != n) {
      fail(file, "truncated: the data holds " + std::to_string(point) + " of the " + std::to_string(n) +
                     " points its header says; copy the capture again");
    }
  }

  for (const auto& f : header.fields) {
    FieldView v;
    v.type = pcdType(f);
    if (by_field) {
      v.base = data_.get() + n * f.offset;  // field blocks follow each other in header order
      v.stride = static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
    } else {
      v.base = data_.get() + f.offset;
      v.stride = header.point_size;
    }
    views_.push_back(v);
  }
}

const FieldView* PcdBody::field(std::string_view name) const {
  for (std::size_t i = 0; i < header_.fields.size(); ++i) {
    if (header_.fields[i].name == name) return &views_[i];
  }
  return nullptr;
}

}  // namespace gantrycal::filters::detail
