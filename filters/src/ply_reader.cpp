// Organized PLY: header checks, vertex decoding and a writer. Implements docs/dataset-format.md
// (and ../shared/spec/dataset-format.md), "Other capture formats (additive to version 1)",
// organized PLY: ascii / binary_little_endian / binary_big_endian 1.0, one `element vertex` of
// W x H points in row order, x y z float or double, grid from `obj_info num_cols` / `num_rows`.
#include <gantrycal/filters/capture_error.h>
#include <gantrycal/filters/ply_reader.h>

#include "reader_common.h"
#include "ply_body.h"

#include "ascii_number.h"
#include "fresh_memory.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace gantrycal::filters {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const fs::path& file, const std::string& what) { detail::failLoading(file, what); }
[[noreturn]] void failHeader(const fs::path& file, const std::string& what) { detail::failHeader(file, "PLY", what); }

std::optional<PlyScalar> parseScalar(std::string_view t) {
  if (t == "char" || t == "int8") return PlyScalar::int8;
  if (t == "uchar" || t == "uint8") return PlyScalar::uint8;
  if (t == "short" || t == "int16") return PlyScalar::int16;
  if (t == "ushort" || t == "uint16") return PlyScalar::uint16;
  if (t == "int" || t == "int32") return PlyScalar::int32;
  if (t == "uint" || t == "uint32") return PlyScalar::uint32;
  if (t == "float" || t == "float32") return PlyScalar::float32;
  if (t == "double" || t == "float64") return PlyScalar::float64;
  return std::nullopt;
}

std::vector<std::string> tokens(const std::string& line) { return detail::headerTokens(line); }

std::uint64_t parseCount(const fs::path& file, const std::string& what, const std::string& text) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) {
    failHeader(file, what + " '" + text.substr(0, 40) + "' is not a whole number");
  }
  return v;
}

constexpr std::uint64_t kMaxSide = 1u << 20;           // as for PCD
constexpr std::uint64_t kMaxCount = kMaxSide * kMaxSide;  // of any element
constexpr std::size_t kMaxProperties = 1024;

/// The header's lines up to and including end_header, into `h` (format, elements, obj_info).
void readHeaderLines(const fs::path& file, std::istream& in, PlyHeader& h) {
  constexpr std::size_t kMaxHeaderBytes = 1 << 20;
  std::string line;
  std::size_t consumed = 0;
  bool have_format = false, ended = false;
  std::getline(in, line);
  consumed += line.size() + 1;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "ply") fail(file, "not a PLY file (it does not start with the line 'ply')");
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) failHeader(file, "no end_header line in its first MiB");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto t = tokens(line);
    if (t.empty()) continue;
    const std::string& key = t[0];
    if (key == "comment") continue;
    if (key == "end_header") {
      if (t.size() != 1) failHeader(file, "'" + line.substr(0, 60) + "'");
      ended = true;
      break;
    }
    if (key == "format") {
      if (t.size() != 3 || t[2] != "1.0") failHeader(file, "format line '" + line.substr(0, 60) + "' (expected e.g. 'format binary_little_endian 1.0')");
      if (t[1] == "ascii") {
        h.format = PlyHeader::Format::ascii;
      } else if (t[1] == "binary_little_endian") {
        h.format = PlyHeader::Format::binary_little_endian;
      } else if (t[1] == "binary_big_endian") {
        h.format = PlyHeader::Format::binary_big_endian;
      } else {
        failHeader(file, "format '" + t[1].substr(0, 40) + "' (expected ascii, binary_little_endian or binary_big_endian)");
      }
      have_format = true;
    } else if (key == "obj_info") {
      // PCL's convention for the grid of an organized cloud.
      if (t.size() == 3 && (t[1] == "num_cols" || t[1] == "num_rows")) {
        (t[1] == "num_cols" ? h.num_cols : h.num_rows) = parseCount(file, "obj_info " + t[1], t[2]);
      }
    } else if (key == "element") {
      if (t.size() != 3) failHeader(file, "element line '" + line.substr(0, 60) + "' (expected 'element NAME COUNT')");
      if (h.elements.size() >= 64) failHeader(file, "more than 64 elements");
      PlyHeader::Element e;
      e.name = t[1];
      e.count = parseCount(file, "element " + t[1] + " count", t[2]);
      if (e.count > kMaxCount) failHeader(file, "element " + e.name + " claims " + t[2] + " entries");
      h.elements.push_back(e);
    } else if (key == "property") {
      if (h.elements.empty()) failHeader(file, "a property line before any element line");
      PlyHeader::Element& e = h.elements.back();
      if (e.properties.size() >= kMaxProperties) failHeader(file, "element " + e.name + " has over 1024 properties");
      PlyHeader::Property p;
      if (t.size() == 5 && t[1] == "list") {
        const auto count_type = parseScalar(t[2]);
        const auto type = parseScalar(t[3]);
        if (!count_type || !type) {
          fail(file, "unknown PLY property type in '" + line.substr(0, 60) +
                         "' (known: char uchar short ushort int uint float double, or int8 ... float64); export "
                         "the capture again with standard types");
        }
        if (*count_type == PlyScalar::float32 || *count_type == PlyScalar::float64) {
          failHeader(file, "list '" + t[4] + "' has a floating-point length type");
        }
        p.is_list = true;
        p.count_type = *count_type;
        p.type = *type;
        p.name = t[4];
        e.has_lists = true;
      } else if (t.size() == 3) {
        const auto type = parseScalar(t[1]);
        if (!type) {
          fail(file, "property '" + t[2].substr(0, 40) + "' of element " + e.name + " has the unknown type '" +
                         t[1].substr(0, 40) +
                         "' (known: char uchar short ushort int uint float double, or int8 ... float64); export "
                         "the capture again with standard types");
        }
        p.type = *type;
        p.name = t[2];
        p.offset = e.record_size;
        e.record_size += sizeOf(p.type);
      } else {
        failHeader(file, "property line '" + line.substr(0, 60) + "'");
      }
      for (const auto& q : e.properties) {
        if (q.name == p.name) failHeader(file, "element " + e.name + " has property '" + p.name + "' twice");
      }
      e.properties.push_back(p);
    } else {
      failHeader(file, "unexpected line '" + line.substr(0, 60) + "'");
    }
  }
  if (!ended) failHeader(file, "the file ends inside its header (no end_header line)");
  if (!have_format) failHeader(file, "no format line");
  h.data_offset = consumed;
}

/// The vertex element: present once, no lists, x y z float or double.
void checkVertex(const fs::path& file, PlyHeader& h) {
  bool found = false;
  for (std::size_t i = 0; i < h.elements.size(); ++i) {
    if (h.elements[i].name != "vertex") continue;
    if (found) failHeader(file, "two 'element vertex' lines");
    found = true;
    h.vertex_index = i;
  }
  if (!found) fail(file, "has no 'element vertex'; a capture's PLY holds the points as its vertex element");
  const PlyHeader::Element& v = h.vertex();
  for (const auto& p : v.properties) {
    if (p.is_list) {
      fail(file, "its vertex element has the list property '" + p.name +
                     "'; an organized capture has one point per vertex: export the points only (no per-vertex lists)");
    }
  }
  for (const char* axis : {"x", "y", "z"}) {
    const auto* p = v.property(axis);
    if (!p) fail(file, std::string("has no vertex property '") + axis + "'; a capture needs x y z");
    if (p->type != PlyScalar::float32 && p->type != PlyScalar::float64) {
      fail(file, std::string("vertex property '") + axis + "' is " + std::string(toString(p->type)) +
                     "; x y z must be float or double");
    }
  }
  if (v.count == 0) fail(file, "its vertex element is empty (element vertex 0): the capture holds no points");
  if (v.record_size > (1u << 16)) failHeader(file, std::to_string(v.record_size) + " bytes per vertex");
}

/// The file can hold the vertices the header claims (checked before anything is allocated).
void checkDataFits(const fs::path& file, std::uint64_t file_size, PlyHeader& h) {
  const PlyHeader::Element& v = h.vertex();
  const std::uint64_t available = file_size > h.data_offset ? file_size - h.data_offset : 0;
  if (h.format == PlyHeader::Format::ascii) {
    // Every value takes at least two characters ("0 ").
    if (v.count * v.properties.size() * 2 > available + 1) {
      fail(file, "truncated: the header says " + std::to_string(v.count) + " vertices but the file holds only " +
                     std::to_string(available) + " bytes of text; copy the capture again");
    }
    return;
  }
  std::uint64_t before = 0;
  for (std::size_t i = 0; i < h.vertex_index; ++i) {
    const auto& e = h.elements[i];
    if (e.has_lists) {
      fail(file, "element " + e.name + " (with list properties) comes before the vertex element; export the "
                 "capture with the vertices first");
    }
    before += e.count * e.record_size;
  }
  h.vertex_offset = h.data_offset + before;
  const std::uint64_t needed = before + v.count * v.record_size;
  if (needed > available) {
    const std::string what = needed / 4 > file_size ? "truncated, or its header is corrupt" : "truncated";
    fail(file, what + ": the header says " + std::to_string(v.count) + " vertices of " + std::to_string(v.record_size) +
                   " bytes (" + std::to_string(needed) + " bytes with the elements before them) but the file holds " +
                   std::to_string(available) + " bytes of data; copy the capture again");
  }
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename T>
T loadSwapped(const std::uint8_t* p) {
  std::uint8_t b[sizeof(T)];
  for (std::size_t k = 0; k < sizeof(T); ++k) b[k] = p[sizeof(T) - 1 - k];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Parses one ascii token as `type` into `out` (native byte order).
bool parseToken(std::string_view token, PlyScalar type, std::uint8_t* out) {
  switch (type) {
    case PlyScalar::int8: return detail::parseNumber<std::int8_t>(token, out);
    case PlyScalar::uint8: return detail::parseNumber<std::uint8_t>(token, out);
    case PlyScalar::int16: return detail::parseNumber<std::int16_t>(token, out);
    case PlyScalar::uint16: return detail::parseNumber<std::uint16_t>(token, out);
    case PlyScalar::int32: return detail::parseNumber<std::int32_t>(token, out);
    case PlyScalar::uint32: return detail::parseNumber<std::uint32_t>(token, out);
    case PlyScalar::float32: return detail::parseNumber<float>(token, out);
    case PlyScalar::float64: return detail::parseNumber<double>(token, out);
  }
  return false;
}

/// Splits `line` at blanks into `out`, stopping once it holds more than `limit` tokens.
void split(const std::string& line, std::size_t limit, std::vector<std::string_view>& out) {
  out.clear();
  for (std::size_t i = 0; i < line.size();) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.emplace_back(line.data() + start, i - start);
    if (out.size() > limit) break;
  }
}

}  // namespace

std::string_view toString(PlyScalar type) {
  switch (type) {
    case PlyScalar::int8: return "char";
    case PlyScalar::uint8: return "uchar";
    case PlyScalar::int16: return "short";
    case PlyScalar::uint16: return "ushort";
    case PlyScalar::int32: return "int";
    case PlyScalar::uint32: return "uint";
    case PlyScalar::float32: return "float";
    case PlyScalar::float64: return "double";
  }
  return "?";
}

std::size_t sizeOf(PlyScalar type) {
  switch (type) {
    case PlyScalar::int8: case PlyScalar::uint8: return 1;
    case PlyScalar::int16: case PlyScalar::uint16: return 2;
    case PlyScalar::int32: case PlyScalar::uint32: case PlyScalar::float32: return 4;
    case PlyScalar::float64: return 8;
  }
  return 0;
}

std::string_view toString(PlyHeader::Format format) {
  switch (format) {
    case PlyHeader::Format::ascii: return "ascii";
    case PlyHeader::Format::binary_little_endian: return "binary_little_endian";
    case PlyHeader::Format::binary_big_endian: return "binary_big_endian";
  }
  return "?";
}

const PlyHeader::Property* PlyHeader::Element::property(std::string_view name) const {
  for (const auto& p : properties) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

bool isPlyFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {0, 0, 0, 0};
  if (!in.read(magic, 4)) return false;
  return std::memcmp(magic, "ply", 3) == 0 && (magic[3] == '\n' || magic[3] == '\r');
}

PlyHeader readPlyHeader(const fs::path& file) {
  const std::uint64_t file_size = detail::checkedFileSize(file);
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, std::string("cannot open: ") + std::strerror(errno));
  PlyHeader h;
  readHeaderLines(file, in, h);
  checkVertex(file, h);
  if (h.num_cols > kMaxSide || h.num_rows > kMaxSide) {
    failHeader(file, "obj_info num_cols " + std::to_string(h.num_cols) + " x num_rows " + std::to_string(h.num_rows));
  }
  checkDataFits(file, file_size, h);
  return h;
}

namespace detail {

double PlyView::at(std::size_t i) const {
  const std::uint8_t* p = base + i * stride;
  if (swap) {
    switch (type) {
      case PlyScalar::int8: return load<std::int8_t>(p);
      case PlyScalar::uint8: return *p;
      case PlyScalar::int16: return loadSwapped<std::int16_t>(p);
      case PlyScalar::uint16: return loadSwapped<std::uint16_t>(p);
      case PlyScalar::int32: return loadSwapped<std::int32_t>(p);
      case PlyScalar::uint32: return loadSwapped<std::uint32_t>(p);
      case PlyScalar::float32: return loadSwapped<float>(p);
      case PlyScalar::float64: return loadSwapped<double>(p);
    }
  }
  switch (type) {
    case PlyScalar::int8: return load<std::int8_t>(p);
    case PlyScalar::uint8: return *p;
    case PlyScalar::int16: return load<std::int16_t>(p);
    case PlyScalar::uint16: return load<std::uint16_t>(p);
    case PlyScalar::int32: return load<std::int32_t>(p);
    case PlyScalar::uint32: return load<std::uint32_t>(p);
    case PlyScalar::float32: return load<float>(p);
    case PlyScalar::float64: return load<double>(p);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

PlyBody::PlyBody(const fs::path& file, const PlyHeader& header) : vertex_(header.vertex()) {
  // readPlyHeader guarantees: no lists in the vertex element, record_size <= 64 KiB, and that the
  // file holds the binary vertices (or at least 2 characters per ascii value).
  const std::size_t n = static_cast<std::size_t>(vertex_.count);
  const std::size_t rec = vertex_.record_size;
  const std::size_t bytes = n * rec;
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, std::string("cannot open: ") + std::strerror(errno));
  data_.reset(new std::uint8_t[bytes]);  // not zero-filled: read or parsed into, every byte
  adviseHugePages(data_.get(), bytes);
  if (header.format != PlyHeader::Format::ascii) {
    in.seekg(static_cast<std::streamoff>(header.vertex_offset));
    if (!in.read(reinterpret_cast<char*>(data_.get()), static_cast<std::streamsize>(bytes))) {
      fail(file, "truncated: the data ends before its " + std::to_string(n) + " vertices; copy the capture again");
    }
  } else {
    in.seekg(static_cast<std::streamoff>(header.data_offset));
    std::string line;
    std::size_t line_no = 0;
    std::vector<std::string_view> tok;
    // Elements before the vertex element: one line per entry, skipped.
    for (std::size_t e = 0; e < header.vertex_index; ++e) {
      for (std::uint64_t k = 0; k < header.elements[e].count;) {
        if (!std::getline(in, line)) {
          fail(file, "truncated: the data ends inside element " + header.elements[e].name + "; copy the capture again");
        }
        ++line_no;
        if (line.find_first_not_of(" \t\r") != std::string::npos) ++k;
      }
    }
    const std::size_t values = vertex_.properties.size();
    tok.reserve(values + 1);
    std::size_t point = 0;
    while (point < n && std::getline(in, line)) {
      ++line_no;
      split(line, values, tok);
      if (tok.empty()) continue;
      const std::string where = "corrupt: data line " + std::to_string(line_no) + " (vertex " + std::to_string(point) + ")";
      if (tok.size() != values) {
        fail(file, where + " has " + (tok.size() > values ? "more than " : "") + std::to_string(tok.size()) +
                       " values but the vertex element has " + std::to_string(values) + " properties; copy the capture again");
      }
      std::uint8_t* out = data_.get() + point * rec;
      for (std::size_t k = 0; k < values; ++k) {
        const auto& p = vertex_.properties[k];
        if (!parseToken(tok[k], p.type, out + p.offset)) {
          fail(file, where + ": '" + std::string(tok[k].substr(0, 40)) + "' is not a " + std::string(toString(p.type)) +
                         " value for property '" + p.name + "'; copy the capture again");
        }
      }
      ++point;
    }
    if (point != n) {
      fail(file, "truncated: the data holds " + std::to_string(point) + " of the " + std::to_string(n) +
                     " vertices its header says; copy the capture again");
    }
  }
  const bool swap = header.format == PlyHeader::Format::binary_big_endian;
  for (const auto& p : vertex_.properties) views_.push_back({data_.get() + p.offset, rec, p.type, swap});
}

const PlyView* PlyBody::property(std::string_view name) const {
  for (std::size_t i = 0; i < vertex_.properties.size(); ++i) {
    if (vertex_.properties[i].name == name) return &views_[i];
  }
  return nullptr;
}

}  // namespace detail

void writeOrganizedPly(const fs::path& file, std::size_t width, std::size_t height, const float* xyz,
                       const std::uint8_t* grey, const std::uint8_t* bgr, const PlyWriteOptions& o) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
  const std::size_t n = width * height;
  const char* coord = o.doubles ? "double" : "float";
  out << "ply\nformat " << toString(o.format) << " 1.0\ncomment written by gantrycal\n";
  if (o.write_grid_size) out << "obj_info num_cols " << width << "\nobj_info num_rows " << height << "\n";
  out << "element vertex " << n << "\nproperty " << coord << " x\nproperty " << coord << " y\nproperty " << coord
      << " z\n";
  if (bgr) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (grey) out << "property uchar intensity\n";
  out << "end_header\n";
  const bool big = o.format == PlyHeader::Format::binary_big_endian;
  auto put = [&](const void* p, std::size_t size) {
    const auto* b = static_cast<const char*>(p);
    if (!big) {
      out.write(b, static_cast<std::streamsize>(size));
      return;
    }
    char r[8];
    for (std::size_t k = 0; k < size; ++k) r[k] = b[size - 1 - k];
    out.write(r, static_cast<std::streamsize>(size));
  };
  if (o.format == PlyHeader::Format::ascii) {
    out.precision(o.doubles ? 17 : 9);
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const float v = xyz[3 * i + static_cast<std::size_t>(k)];
        if (std::isnan(v)) {
          out << "nan";
        } else {
          out << v;
        }
        out << (k < 2 ? " " : "");
      }
      if (bgr) out << ' ' << int(bgr[3 * i + 2]) << ' ' << int(bgr[3 * i + 1]) << ' ' << int(bgr[3 * i]);
      if (grey) out << ' ' << int(grey[i]);
      out << '\n';
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const float v = xyz[3 * i + static_cast<std::size_t>(k)];
        if (o.doubles) {
          const double d = v;
          put(&d, 8);
        } else {
          put(&v, 4);
        }
      }
      if (bgr) {
        const std::uint8_t rgb[3] = {bgr[3 * i + 2], bgr[3 * i + 1], bgr[3 * i]};
        out.write(reinterpret_cast<const char*>(rgb), 3);
      }
      if (grey) out.put(static_cast<char>(grey[i]));
    }
  }
  out.close();
  if (!out) throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
}

}  // namespace gantrycal::filters
