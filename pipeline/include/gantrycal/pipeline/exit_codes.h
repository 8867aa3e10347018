#pragma once
// Exit codes of every gantrycal command (docs/outputs.md).
namespace gantrycal::pipeline {

inline constexpr int kExitOk = 0;           ///< success
inline constexpr int kExitNotPossible = 1;  ///< calibration not possible from this data
inline constexpr int kExitBadInput = 2;     ///< usage, unreadable or malformed input

}  // namespace gantrycal::pipeline
