#pragma once
// The one exception of capture loading (PCD, PLY, depth map), in a header without PCL.
#include <stdexcept>

namespace gantrycal::filters {

/// Thrown for a capture that cannot be loaded; the message names the file and what to do.
class CaptureLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gantrycal::filters
