// The markup of report.html's figures (svg.h).
#include "svg.h"

#include <gantrycal/pipeline/report.h>

#include <fmt/format.h>

#include <stdexcept>

namespace gantrycal::pipeline::reporting {

SvgNumber::SvgNumber(double length) : text_(fmt::format("{:.1f}", length)) {}

SvgNumber SvgNumber::fraction(double f) { return SvgNumber(Text{}, fmt::format("{:.3f}", f)); }

std::string svgNumbers(std::initializer_list<SvgNumber> numbers) {
  std::string out;
  for (const SvgNumber& n : numbers) {
    if (!out.empty()) out += ' ';
    out += n.text();
  }
  return out;
}

SvgPath& SvgPath::to(char command, std::initializer_list<SvgNumber> numbers) {
  d_ += command;
  d_ += svgNumbers(numbers);
  return *this;
}

void Svg::startTag(const char* name, const SvgAttributes& attributes) {
  out_ += '<';
  out_ += name;
  for (const SvgAttribute& a : attributes) {
    out_ += ' ';
    out_ += a.name;
    out_ += "='";
    out_ += htmlEscape(a.value.text());
    out_ += '\'';
  }
}

Svg& Svg::open(const char* name, const SvgAttributes& attributes) {
  startTag(name, attributes);
  out_ += '>';
  open_.push_back(name);
  return *this;
}

Svg& Svg::close() {
  if (open_.empty()) throw std::logic_error("report.html: a figure closes an element it did not open");
  out_ += "</";
  out_ += open_.back();
  out_ += '>';
  open_.pop_back();
  return *this;
}

Svg& Svg::element(const char* name, const SvgAttributes& attributes) {
  startTag(name, attributes);
  out_ += "/>";
  return *this;
}

Svg& Svg::element(const char* name, const SvgAttributes& attributes, std::string_view text) {
  open(name, attributes);
  this->text(text);
  return close();
}

Svg& Svg::text(std::string_view text) {
  out_ += htmlEscape(std::string(text));
  return *this;
}

Svg& Svg::literalText(std::string_view text) {
  if (text.find_first_of("<>&") != std::string_view::npos) {
    throw std::logic_error("report.html: a figure's fixed text holds markup: " + std::string(text));
  }
  out_ += text;
  return *this;
}

std::string Svg::str() && {
  if (!open_.empty()) throw std::logic_error(std::string("report.html: a figure leaves <") + open_.back() + "> open");
  return std::move(out_);
}

}  // namespace gantrycal::pipeline::reporting
