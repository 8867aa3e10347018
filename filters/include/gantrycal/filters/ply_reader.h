#pragma once
// Organized PLY captures (docs/dataset-format.md, "Other capture formats": organized PLY). The
// header is read and checked here without reading the data, as readPcdHeader does for PCD;
// loadCapture() (capture_loader.h) reads the points. No PCL in this header.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gantrycal::filters {

/// Scalar types of PLY properties (both spellings are accepted: char/int8, uchar/uint8, short/int16,
/// ushort/uint16, int/int32, uint/uint32, float/float32, double/float64).
enum class PlyScalar : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
std::string_view toString(PlyScalar type);
std::size_t sizeOf(PlyScalar type);

/// The facts of a PLY header that the loader checks before any allocation.
struct PlyHeader {
  enum class Format { ascii, binary_little_endian, binary_big_endian };
  struct Property {
    std::string name;
    PlyScalar type = PlyScalar::float32;  ///< the value type (of a list: of its entries)
    bool is_list = false;
    PlyScalar count_type = PlyScalar::uint8;  ///< a list's length type
    std::size_t offset = 0;  ///< byte offset inside one record (elements without lists)
  };
  struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::vector<Property> properties;
    bool has_lists = false;
    std::size_t record_size = 0;  ///< bytes per binary record (elements without lists)
    const Property* property(std::string_view name) const;
  };
  Format format = Format::ascii;
  std::vector<Element> elements;
  std::size_t vertex_index = 0;     ///< which of `elements` is `vertex`
  std::uint64_t num_cols = 0;       ///< `obj_info num_cols W`; 0 when absent
  std::uint64_t num_rows = 0;       ///< `obj_info num_rows H`; 0 when absent
  std::size_t data_offset = 0;      ///< byte offset of the data (just after `end_header`)
  std::uint64_t vertex_offset = 0;  ///< binary: byte offset of the vertex data (0 when elements with lists precede it)

  const Element& vertex() const { return elements[vertex_index]; }
};

std::string_view toString(PlyHeader::Format format);

/// True when `file` starts with the PLY magic line ("ply"); false for anything else, including
/// a file that cannot be read.
bool isPlyFile(const std::filesystem::path& file);

/// Reads and checks the header of a PLY file without reading its data: format, elements and
/// their properties (known types, no list in the vertex element, x y z present as float or
/// double), sizes bounded, and that the file is large enough for the vertices it claims (so a
/// corrupt header cannot make the reader allocate gigabytes). It does not decide the grid
/// (num_cols / num_rows may be absent: loadCapture then takes the image's size). Throws
/// CaptureLoadError naming the file and what to do.
PlyHeader readPlyHeader(const std::filesystem::path& file);

/// How writeOrganizedPly lays out its data.
struct PlyWriteOptions {
  PlyHeader::Format format = PlyHeader::Format::binary_little_endian;
  bool doubles = false;           ///< x y z as double instead of float
  bool write_grid_size = true;    ///< the `obj_info num_cols / num_rows` lines
};

/// Writes an organized cloud of `width` x `height` points (row order; xyz holds 3 floats per
/// point, NaN for holes) with an optional pixel-aligned 8-bit grey or BGR image (`grey` with
/// width * height bytes, or `bgr` with 3 bytes per pixel; at most one of them) as a PLY file in
/// the form loadCapture reads. Throws std::runtime_error when the file cannot be written.
void writeOrganizedPly(const std::filesystem::path& file, std::size_t width, std::size_t height, const float* xyz,
                       const std::uint8_t* grey, const std::uint8_t* bgr, const PlyWriteOptions& options = {});

}  // namespace gantrycal::filters
