#pragma once
// Exit codes of every gantrycal command (docs/outputs.md).
namespace gantrycal::pipeline {

inline constexpr int kExitOk = 0;           ///< success
inline constexpr int kExitNotPossible = 1;  ///< calibration not possible from this data
inline constexpr int kExitBadInput = 2;     ///< usage, unreadable or malformed input
/// An internal error (a std::logic_error: a bug in gantrycal, not a fault of the input); the
/// message says so and asks for a report, so it is never taken for the user's bad input.
inline constexpr int kExitInternal = 3;

}  // namespace gantrycal::pipeline
