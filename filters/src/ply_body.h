#pragma once
// Internal to gantrycal::filters: the vertex data of a PLY file whose header readPlyHeader has
// checked (docs/dataset-format.md, "Other capture formats": organized PLY). Decoded from the file
// directly, one copy of the vertices in memory; no PCL here.
#include <gantrycal/filters/ply_reader.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string_view>
#include <vector>

namespace gantrycal::filters::detail {

/// Where one vertex property's values are: vertex i's value is at base + i * stride, in the
/// file's byte order (`swap`: big endian on this little-endian machine).
struct PlyView {
  const std::uint8_t* base = nullptr;
  std::size_t stride = 0;
  PlyScalar type = PlyScalar::float32;
  bool swap = false;
  double at(std::size_t i) const;
};

/// The decoded vertex element of one PLY file.
class PlyBody {
 public:
  /// Reads the vertex data of `file` described by `header`; throws CaptureLoadError naming the
  /// file (truncated, malformed ascii line) and never reads past what it allocated.
  PlyBody(const std::filesystem::path& file, const PlyHeader& header);
  /// The view of vertex property `name`, or nullptr when the vertex element has none.
  const PlyView* property(std::string_view name) const;

 private:
  const PlyHeader::Element& vertex_;
  std::unique_ptr<std::uint8_t[]> data_;  // not zero-filled: every byte is written before use
  std::vector<PlyView> views_;           // one per vertex property, same order
};

}  // namespace gantrycal::filters::detail
