#pragma once
// Internal to gantrycal::filters: decoding the data of a PCD file whose header readPcdHeader has
// checked. The loader decodes the data itself instead of calling pcl::PCDReader: the fuzzer
// (test/fuzz/fuzz_capture_loader.cpp) found files that pass every header check and still make
// PCL 1.13's reader read out of bounds (malformed ascii data), and decoding straight from the
// file keeps one copy of the points in memory instead of PCL's mapped file plus blob.
#include <gantrycal/filters/capture_loader.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string_view>
#include <vector>

namespace gantrycal::filters::detail {

/// Element type of a PCD field.
enum class PcdType : std::uint8_t { i8, u8, i16, u16, i32, u32, i64, u64, f32, f64 };
PcdType pcdType(const PcdHeader::Field& field);
const char* typeName(PcdType type);

/// Where one field's values are in a decoded body: the first element of point i is at
/// base + i * stride (binary and ascii data are stored point by point, binary_compressed data
/// field by field).
struct FieldView {
  const std::uint8_t* base = nullptr;
  std::size_t stride = 0;
  PcdType type = PcdType::f32;
  double at(std::size_t i) const;  ///< first element of point i as a double
};

/// The decoded points of one PCD file.
class PcdBody {
 public:
  /// Reads and decodes the data of `file` described by `header`; throws CaptureLoadError naming
  /// the file (truncated, corrupt compressed block, malformed ascii line) and never reads past
  /// what it allocated.
  PcdBody(const std::filesystem::path& file, const PcdHeader& header);

  /// The view of field `name`, or nullptr when the file has none.
  const FieldView* field(std::string_view name) const;

 private:
  const PcdHeader& header_;
  std::unique_ptr<std::uint8_t[]> data_;  // not zero-filled: every byte is written before use
  std::vector<FieldView> views_;  // one per header field, same order
};

}  // namespace gantrycal::filters::detail
