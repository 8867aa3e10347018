#include "gantrycal/calib/naming.h"

namespace gantrycal::calib {
namespace {

std::string name(const std::function<std::string(int)>& f, const char* word, int i) {
  return f ? f(i) : std::string(word) + " " + std::to_string(i);
}

}  // namespace

std::string Naming::ofCapture(int k) const { return name(capture, "capture", k); }
std::string Naming::ofMarker(int id) const { return name(marker, "marker", id); }
std::string Naming::ofContact(int c) const { return name(contact, "contact", c); }
std::string Naming::ofCheck(int c) const { return name(check, "check", c); }

}  // namespace gantrycal::calib
