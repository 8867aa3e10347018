// The SVG builder of report.html's figures (pipeline/src/svg.h, internal to the report): data is
// escaped once where it is written, numbers are written one way, and a figure that leaves an
// element open, closes one it never opened or passes markup as fixed text is refused.
#include "../../pipeline/src/svg.h"

#include <catch2/catch.hpp>

#include <stdexcept>
#include <string>

using gantrycal::pipeline::reporting::Svg;
using gantrycal::pipeline::reporting::SvgNumber;
using gantrycal::pipeline::reporting::svgNumbers;
using gantrycal::pipeline::reporting::SvgPath;

TEST_CASE("svg: text and attribute values from the data are escaped where they are written", "[report][svg]") {
  Svg svg;
  svg.open("g", {{"class", "cap"}, {"data-id", "y <&>'\""}})
      .element("title", {}, "capture 'y <&>'")
      .text("a & b")
      .close();
  CHECK(std::move(svg).str() ==
        "<g class='cap' data-id='y &lt;&amp;&gt;&#39;&quot;'><title>capture &#39;y &lt;&amp;&gt;&#39;</title>"
        "a &amp; b</g>");
}

TEST_CASE("svg: integers as they are, lengths with one decimal, fractions with three", "[report][svg]") {
  CHECK(SvgNumber(248).text() == "248");
  CHECK(SvgNumber(-3).text() == "-3");
  CHECK(SvgNumber(12.345).text() == "12.3");
  CHECK(SvgNumber(12.0).text() == "12.0");
  CHECK(SvgNumber::fraction(0.12345).text() == "0.123");
  CHECK(svgNumbers({0, 0, 640.5, 480}) == "0 0 640.5 480");
  CHECK(SvgPath().to('M', {12, 248}).to('h', {28}).to('V', {3.26}).to('Z').str() == "M12 248h28V3.3Z");

  Svg svg;
  svg.element("rect", {{"x", 1}, {"y", 2.04}, {"d", SvgPath().to('M', {1, 2})}});
  CHECK(std::move(svg).str() == "<rect x='1' y='2.0' d='M1 2'/>");
}

TEST_CASE("svg: a figure left open, an element closed twice and markup passed as fixed text are refused",
          "[report][svg]") {
  Svg open_figure;
  open_figure.open("svg").open("g").close();
  CHECK_THROWS_WITH(std::move(open_figure).str(), Catch::Contains("leaves <svg> open"));

  Svg closed_twice;
  closed_twice.open("g").close();
  CHECK_THROWS_AS(closed_twice.close(), std::logic_error);

  Svg fixed_text;
  CHECK_THROWS_AS(fixed_text.literal("a <b>bold</b> claim"), std::logic_error);
  fixed_text.literal("the checks' errors");
  CHECK(std::move(fixed_text).str() == "the checks' errors");
}
