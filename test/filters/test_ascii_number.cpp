// The ascii number tokens of PCD (DATA ascii) and PLY (format ascii) bodies (filters/src/
// ascii_number.h, shared by both readers): the whole token or nothing, every declared type, and
// values beyond a type's range read as IEEE rounding would give them, never by an undefined cast.
#include "../../filters/src/ascii_number.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>

using gantrycal::filters::detail::overflows;
using gantrycal::filters::detail::parseNumber;

namespace {

template <typename T>
std::optional<T> parse(const std::string& token) {
  std::uint8_t bytes[sizeof(T)] = {};
  if (!parseNumber<T>(token, bytes)) return std::nullopt;
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return v;
}

}  // namespace

TEST_CASE("ascii numbers: integers of each width, whole tokens only", "[filters][ascii]") {
  CHECK(parse<std::uint8_t>("255") == std::uint8_t{255});
  CHECK_FALSE(parse<std::uint8_t>("256"));  // out of the declared type's range: refused, not wrapped
  CHECK_FALSE(parse<std::uint8_t>("-1"));
  CHECK(parse<std::int8_t>("-128") == std::int8_t{-128});
  CHECK(parse<std::int16_t>("+300") == std::int16_t{300});
  CHECK(parse<std::uint32_t>("4294967295") == std::uint32_t{4294967295u});
  CHECK(parse<std::int64_t>("-9223372036854775808") == std::numeric_limits<std::int64_t>::min());
  CHECK_FALSE(parse<std::int32_t>("12abc"));
  CHECK_FALSE(parse<std::int32_t>("1.5"));
  CHECK_FALSE(parse<std::int32_t>(""));
  CHECK_FALSE(parse<std::int32_t>("+"));
}

TEST_CASE("ascii numbers: floating tokens, nan and inf, no locale", "[filters][ascii]") {
  CHECK(parse<float>("1.5") == 1.5f);
  CHECK(parse<double>("+0.25") == 0.25);
  CHECK(parse<double>("-2e3") == -2000.0);
  CHECK(parse<float>(".5") == 0.5f);
  CHECK(std::isnan(*parse<float>("nan")));
  CHECK(parse<double>("-inf") == -std::numeric_limits<double>::infinity());
  CHECK_FALSE(parse<float>("1,5"));  // a decimal comma is not a number, whatever the locale
  CHECK_FALSE(parse<float>("1.5x"));
  CHECK_FALSE(parse<double>("e5"));
}

TEST_CASE("ascii numbers: beyond a type's range is infinity, below it zero", "[filters][ascii]") {
  // Beyond double: +-infinity, with the token's sign.
  CHECK(parse<double>("1e400") == std::numeric_limits<double>::infinity());
  CHECK(parse<double>("-1e400") == -std::numeric_limits<double>::infinity());
  CHECK(parse<double>(std::string(400, '9')) == std::numeric_limits<double>::infinity());
  // Below double's smallest value: zero (it was read as infinity before), signed.
  CHECK(parse<double>("1e-400") == 0.0);
  const double negative_zero = *parse<double>("-1e-400");
  CHECK(negative_zero == 0.0);
  CHECK(std::signbit(negative_zero));
  CHECK(parse<double>("0." + std::string(400, '0') + "1") == 0.0);
  CHECK(parse<float>("1e-400") == 0.0f);
  // Beyond float but within double: infinity for float (a cast would be undefined behaviour),
  // float's largest value for what rounds to it.
  CHECK(parse<float>("3.5e38") == std::numeric_limits<float>::infinity());
  CHECK(parse<float>("-1e39") == -std::numeric_limits<float>::infinity());
  CHECK(parse<float>("3.40282350e38") == std::numeric_limits<float>::max());
  CHECK(parse<float>("3.4028234663852886e38") == std::numeric_limits<float>::max());
  CHECK(parse<float>("1e-50") == 0.0f);  // in float's range as a cast: rounds to zero
}

TEST_CASE("ascii numbers: which side of double's range a token falls", "[filters][ascii]") {
  CHECK(overflows("1e400"));
  CHECK(overflows("-1e309"));
  CHECK(overflows("0.001e312"));
  CHECK(overflows("000123e306"));
  CHECK(overflows(std::string(400, '9')));
  CHECK_FALSE(overflows("1e-400"));
  CHECK_FALSE(overflows("123e-330"));
  CHECK_FALSE(overflows("0." + std::string(400, '0') + "1"));
  CHECK_FALSE(overflows(".00001e-320"));
  CHECK_FALSE(overflows("0"));
  CHECK_FALSE(overflows("0e99999999999"));
}
