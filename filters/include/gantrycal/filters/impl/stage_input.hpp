#pragma once
// What every organized-cloud stage checks of its input and how it reports a failure, in one place:
// included by the stages' impl/*.hpp only.
#include <exception>
#include <sstream>
#include <string>

namespace gantrycal::filters::detail {

/// "" when `cloud` is set and is an organized grid; otherwise the message, prefixed with `who`:
/// `missing_hint` says how to give the cloud ("call setInputCloud() with ...").
template <typename CloudConstPtr>
std::string organizedInputProblem(const std::string& who, const CloudConstPtr& cloud, const char* missing_hint) {
  std::ostringstream os;
  if (!cloud) {
    os << who << ": no input cloud; " << missing_hint;
  } else if (!cloud->isOrganized() || cloud->width < 2) {
    os << who << ": the input cloud is not organized (width " << cloud->width << ", height " << cloud->height
       << "); give it the sensor's organized grid (height > 1), not a filtered cloud";
  }
  return os.str();
}

/// organizedInputProblem, then the markers: "" when both are given (and the markers not empty,
/// unless `markers_may_be_empty`).
template <typename CloudConstPtr, typename MarkersConstPtr>
std::string cloudAndMarkersProblem(const std::string& who, const CloudConstPtr& cloud, const MarkersConstPtr& markers,
                                   bool markers_may_be_empty) {
  std::string bad = organizedInputProblem(who, cloud, "call setInputCloud() with the capture's organized cloud");
  if (bad.empty() && (!markers || (!markers_may_be_empty && markers->empty())))
    bad = who + ": no markers; call setInputMarkers() with MarkerExtraction's output";
  return bad;
}

/// Runs `body` (which returns a Result with a `message`); an exception out of it (bad_alloc,
/// cv::Exception) becomes a Result whose message is "who: failed (what)": reported, never thrown.
template <typename Result, typename Body>
Result reportingExceptions(const std::string& who, Body&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    Result result;
    result.message = who + ": failed (" + e.what() + ")";
    return result;
  }
}

}  // namespace gantrycal::filters::detail
