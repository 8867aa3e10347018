#pragma once
// Internal: one ascii number token of a PCD (DATA ascii) or PLY (format ascii) body into the
// binary type its header declares, as both readers need it. std::from_chars: no locale (a
// decimal comma never reads "1,5" as 1), the whole token or nothing ("12abc" is refused).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string_view>
#include <type_traits>

namespace gantrycal::filters::detail {

/// Whether a decimal token that std::from_chars found out of double's range is beyond it
/// (overflow) rather than below it (underflow): the decimal exponent of its first non-zero
/// digit, plus the token's own exponent, is >= 0 for any value that overflows (> 1.8e308)
/// and < 0 for any that underflows (< 4.9e-324).
inline bool overflows(std::string_view token) {
  std::size_t i = 0;
  if (i < token.size() && (token[i] == '-' || token[i] == '+')) ++i;
  // Mantissa digits counted from 1; the first non-zero one, digit j of which I are before the
  // point, has the decimal exponent I - j.
  long long digits = 0, integer_digits = 0, first_nonzero = 0;
  bool fraction = false;
  for (; i < token.size(); ++i) {
    const char c = token[i];
    if (c == '.') {
      fraction = true;
      continue;
    }
    if (c < '0' || c > '9') break;
    ++digits;
    if (!fraction) ++integer_digits;
    if (first_nonzero == 0 && c != '0') first_nonzero = digits;
  }
  if (first_nonzero == 0) return false;  // zero: in range
  const long long lead = integer_digits - first_nonzero;
  long long exponent = 0;
  if (i < token.size() && (token[i] == 'e' || token[i] == 'E')) {
    ++i;
    bool negative = false;
    if (i < token.size() && (token[i] == '-' || token[i] == '+')) negative = token[i++] == '-';
    for (; i < token.size() && token[i] >= '0' && token[i] <= '9'; ++i) {
      if (exponent < 100000000) exponent = exponent * 10 + (token[i] - '0');
    }
    if (negative) exponent = -exponent;
  }
  return lead + exponent >= 0;
}

/// Parses `token` (an optional '+' allowed) as a T and stores it at `out` in native byte order;
/// false when it is not a number of that type (an integer out of T's range included). Floating
/// tokens take "nan" and "inf"; beyond the type's range they are +-infinity, below it +-0 (as
/// IEEE rounding gives; a cast of an out-of-range double to float would be undefined).
template <typename T>
bool parseNumber(std::string_view token, std::uint8_t* out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const char* first = token.data();
  const char* last = token.data() + token.size();
  T value{};
  if constexpr (std::is_integral_v<T>) {
    const auto r = std::from_chars(first, last, value);
    if (r.ec != std::errc() || r.ptr != last) return false;
  } else {
    double v = 0.0;
    const auto r = std::from_chars(first, last, v);
    if (r.ptr != last || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) return false;
    const bool negative = !token.empty() && token.front() == '-';
    if (r.ec == std::errc::result_out_of_range) {
      v = overflows(token) ? std::numeric_limits<double>::infinity() : 0.0;
      if (negative) v = -v;
    }
    if constexpr (std::is_same_v<T, float>) {
      // Rounded to nearest, float's largest finite value stands for up to half its last step more.
      constexpr double kFloatOverflow = 3.4028235677973366e38;
      if (std::abs(v) > std::numeric_limits<float>::max()) {
        v = std::abs(v) < kFloatOverflow ? std::numeric_limits<float>::max() : std::numeric_limits<double>::infinity();
        if (negative) v = -v;
      }
    }
    value = static_cast<T>(v);
  }
  std::memcpy(out, &value, sizeof(T));
  return true;
}

}  // namespace gantrycal::filters::detail
