#pragma once
// Length units of the clouds a sensor writes.
#include <optional>
#include <string>
#include <string_view>

namespace gantrycal::filters {

/// Unit of the x y z values in a capture's cloud. gantrycal works in millimetres throughout;
/// clouds in metres are scaled by 1000 when loaded. `automatic` decides from the depth of the
/// valid points (see decideCloudUnits()).
enum class CloudUnits { mm, m, automatic };

/// "mm", "m", "auto".
std::string_view toString(CloudUnits units);

/// Parses "mm", "m" or "auto"; std::nullopt for anything else.
std::optional<CloudUnits> parseCloudUnits(std::string_view text);

}  // namespace gantrycal::filters
