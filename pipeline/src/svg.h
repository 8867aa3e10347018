#pragma once
// Internal to report.html: the one way its figures (report_figures.cpp) write their markup — the
// SVG drawings and the <figure> around each. Text from the data (capture ids, marker names,
// messages) reaches the page only through Svg, which escapes it once, where it is written; every
// number of an attribute or a path is written by SvgNumber, one way for integers, one for
// lengths. The markup is what the page has always been: attributes in single quotes, empty
// elements closed by "/>".
#include <cstddef>
#include <initializer_list>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace gantrycal::pipeline::reporting {

/// A number of a figure: an integer as it is, a length (any double) with one decimal — a tenth of
/// an SVG unit, finer than a screen or a page shows — and a fraction (a gradient's stop) with
/// three, when asked for by name.
class SvgNumber {
 public:
  template <typename T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  SvgNumber(T n) : text_(std::to_string(n)) {}
  SvgNumber(double length);
  static SvgNumber fraction(double f);
  const std::string& text() const { return text_; }

 private:
  struct Text {};
  SvgNumber(Text, std::string text) : text_(std::move(text)) {}
  std::string text_;
};

/// Numbers separated by spaces, as viewBox and stroke-dasharray take them.
std::string svgNumbers(std::initializer_list<SvgNumber> numbers);

/// Path data (the `d` attribute): each command letter followed by its numbers, e.g.
/// SvgPath().to('M', {12, 248}).to('h', {28}) is "M12 248h28".
class SvgPath {
 public:
  SvgPath& to(char command, std::initializer_list<SvgNumber> numbers = {});
  const std::string& str() const { return d_; }

 private:
  std::string d_;
};

/// An attribute's value: text (escaped when written), a number or path data.
class SvgValue {
 public:
  SvgValue(const char* text) : text_(text) {}
  SvgValue(std::string text) : text_(std::move(text)) {}
  template <typename T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  SvgValue(T n) : text_(SvgNumber(n).text()) {}
  SvgValue(double length) : text_(SvgNumber(length).text()) {}
  SvgValue(const SvgNumber& n) : text_(n.text()) {}
  SvgValue(const SvgPath& path) : text_(path.str()) {}
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

struct SvgAttribute {
  const char* name;
  SvgValue value;
};
/// In the order they are written.
using SvgAttributes = std::vector<SvgAttribute>;

/// Writes elements in document order: open() ... close(), element() for one without children.
class Svg {
 public:
  /// <name attributes...>, closed by the next close() that is not an inner element's.
  Svg& open(const char* name, const SvgAttributes& attributes = {});
  /// The end tag of the element opened last and not closed yet.
  Svg& close();
  /// <name attributes.../>
  Svg& element(const char* name, const SvgAttributes& attributes);
  /// <name attributes...>text</name>, the text escaped.
  Svg& element(const char* name, const SvgAttributes& attributes, std::string_view text);
  /// Text content, escaped.
  Svg& text(std::string_view text);
  /// A fixed text of the page, written as it stands in the source: only a string literal can be
  /// passed, and one with markup in it ('<', '>' or '&') is refused (std::logic_error), so no data
  /// comes through here. It keeps the apostrophes the page has always written as they are (text()
  /// writes &#39;, as attributes need).
  template <std::size_t N>
  Svg& literal(const char (&text)[N]) {
    return literalText(std::string_view(text, N - 1));
  }
  /// The markup written; std::logic_error when an element is still open.
  std::string str() &&;

 private:
  Svg& literalText(std::string_view text);
  void startTag(const char* name, const SvgAttributes& attributes);

  std::string out_;
  std::vector<const char*> open_;
};

}  // namespace gantrycal::pipeline::reporting
