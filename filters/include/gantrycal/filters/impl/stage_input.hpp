#pragma once
// What every organized-cloud stage checks of its input and how it reports a failure, in one place:
// included by the stages' impl/*.hpp only.
#include <pcl/console/print.h>

#include <exception>
#include <mutex>
#include <sstream>
#include <string>

namespace gantrycal::filters::detail {

/// For the life of one stage call, PCL's console verbosity held at L_ALWAYS and then restored: a
/// stage never writes to the console (a degenerate cloud would otherwise print PCL's sample
/// consensus warnings a thousand times into the integrator's program; issue 27). PCL's verbosity
/// is one setting for the whole process: while stages run (on any thread) it stays held, and the
/// value found when the first of them started is restored when the last one ends.
class QuietPclConsole {
 public:
  QuietPclConsole() {
    std::lock_guard<std::mutex> lock(state().mutex);
    if (state().depth++ == 0) {
      state().saved = pcl::console::getVerbosityLevel();
      pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
  }
  ~QuietPclConsole() {
    std::lock_guard<std::mutex> lock(state().mutex);
    if (--state().depth == 0) pcl::console::setVerbosityLevel(state().saved);
  }
  QuietPclConsole(const QuietPclConsole&) = delete;
  QuietPclConsole& operator=(const QuietPclConsole&) = delete;

 private:
  struct State {
    std::mutex mutex;
    int depth = 0;
    pcl::console::VERBOSITY_LEVEL saved = pcl::console::L_INFO;
  };
  static State& state() {
    static State s;
    return s;
  }
};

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

/// Runs `body` (which returns a Result with a `message`) with PCL's console quiet; an exception
/// out of it (bad_alloc, cv::Exception) becomes a Result whose message is "who: failed (what)":
/// reported, never thrown.
template <typename Result, typename Body>
Result reportingExceptions(const std::string& who, Body&& body) {
  const QuietPclConsole quiet;
  try {
    return body();
  } catch (const std::exception& e) {
    Result result;
    result.message = who + ": failed (" + e.what() + ")";
    return result;
  }
}

}  // namespace gantrycal::filters::detail
