// gantrycal assist DIR --setup SETUP.yaml: the capture assistant at the cell (docs/assist.md). Watches
// DIR for captures, takes each stop's robot position (typed, or appended to --input FILE), says what
// each capture shows and what to do next, checks the touches, then writes DIR/dataset.yaml and
// calibrates. Every event goes to DIR/assist.log, which `--replay` plays again.
#include "commands.h"

#include <gantrycal/pipeline/assist.h>
#include <gantrycal/pipeline/file_io.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <cmath>
#include <cstdlib>

#include <poll.h>
#include <unistd.h>

namespace gantrycal::app {
namespace fs = std::filesystem;

namespace {

constexpr const char* kLogFormat = "# gantrycal-assist-log/1";

struct AssistArgs {
  std::string dir;
  std::string setup;
  std::string input;
  double target_mm = 0.05;
  int checks = 4;
  int contacts = 2;
  std::string travel;
  int poll_ms = 250;
  double timeout_s = 0.0;
  bool replay = false;
};

/// Lines from standard input or from a file others append to; only whole lines (ending in a
/// newline) are taken, so a line still being written is never read.
class LineSource {
 public:
  explicit LineSource(std::string file) : file_(std::move(file)) {}
  bool fromStdin() const { return file_.empty(); }
  bool ended() const { return ended_; }
  /// The whole lines that arrived, waiting up to `wait_ms` for standard input.
  std::vector<std::string> read(int wait_ms) {
    std::string chunk;
    if (fromStdin()) {
      if (!ended_) {
        pollfd fd{STDIN_FILENO, POLLIN, 0};
        if (::poll(&fd, 1, wait_ms) > 0) {
          char buf[4096];
          const ssize_t n = ::read(STDIN_FILENO, buf, sizeof(buf));
          if (n > 0) {
            chunk.assign(buf, static_cast<std::size_t>(n));
          } else if (n == 0 || errno != EINTR) {
            ended_ = true;
          }
        }
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      std::error_code ec;
      const auto size = fs::file_size(file_, ec);
      if (ec) {
        if (!missing_told_) {
          std::cerr << "waiting: " << file_ << " does not exist yet; its lines are read once it does\n";
          missing_told_ = true;
        }
      } else if (size < offset_) {
        // Lines read again would go to the wrong captures: only what is appended from now on counts.
        std::cerr << "warning: " << file_ << " became shorter (rewritten, not appended to): its lines so far are not "
                  << "read again; only lines appended from now on are read\n";
        offset_ = size;
        pending_.clear();
      }
      std::ifstream in(file_, std::ios::binary);
      if (in && !ec) {
        in.seekg(static_cast<std::streamoff>(offset_));
        std::ostringstream rest;
        rest << in.rdbuf();
        chunk = rest.str();
        offset_ += chunk.size();
      }
    }
    pending_ += chunk;
    std::vector<std::string> lines;
    for (std::size_t nl; (nl = pending_.find('\n')) != std::string::npos;) {
      lines.push_back(pending_.substr(0, nl));
      pending_.erase(0, nl + 1);
    }
    if (ended_ && !pending_.empty()) {  // the last line of a closed input needs no newline
      lines.push_back(pending_);
      pending_.clear();
    }
    return lines;
  }

 private:
  std::string file_;
  std::size_t offset_ = 0;
  std::string pending_;
  bool ended_ = false;
  bool missing_told_ = false;
};

/// The sizes of a capture's files, "N" or "N,M" (cloud or depth first), as the log records them.
std::string fileSizes(const pipeline::CaptureSpec& spec) {
  std::string sizes;
  for (const auto* file : {&spec.source(), spec.image ? &*spec.image : nullptr}) {
    if (!file) continue;
    std::error_code ec;
    const auto size = fs::file_size(*file, ec);
    sizes += (sizes.empty() ? "" : ",") + (ec ? std::string("missing") : std::to_string(size));
  }
  return sizes;
}

std::string oneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  return s;
}

/// The session's end: dataset.yaml written into `out`, then the calibration of it.
int finishSession(const pipeline::AssistSession& session, const fs::path& out, const pipeline::AssistSession::Say& say) {
  if (session.phase() != pipeline::AssistSession::Phase::finished) return kExitNotPossible;
  pipeline::Dataset ds = session.dataset();
  const fs::path file = out / "dataset.yaml";
  ds.file = file;
  try {
    pipeline::saveDataset(ds, file);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  say(fmt::format("wrote dataset.yaml ({} captures, {} contacts, {} checks); calibrating it as `gantrycal calibrate` "
                  "does, into result/",
                  ds.captures.size(), ds.contacts.size(), ds.checks.size()));
  const int code = calibrateDataset(file.string(), (out / "result").string());
  say(fmt::format("calibration: exit {}: {}", code,
                  code == kExitOk           ? "calibrated (result/calibration.yaml)"
                  : code == kExitNotPossible ? "not possible from these data (the error above says why and what to do)"
                  : code == kExitBadInput    ? "refused (the error above says why and what to do)"
                                             : "an internal error (a bug in gantrycal, please report it)"));
  return code;
}

pipeline::AssistSession::Say sayer(std::vector<std::string>& transcript, std::ofstream* file) {
  return [&transcript, file](const std::string& said) {
    const std::string line = oneLine(said);  // one line each, so that assist.txt replays line for line
    std::cout << line << "\n" << std::flush;
    transcript.push_back(line);
    if (file) *file << line << "\n" << std::flush;
  };
}

std::string introLine(const pipeline::Dataset& setup) {
  return fmt::format("assist: board {}, mounting {}; capture the board, {}", setup.board.describe(), pipeline::toString(setup.mounting),
                     setup.mounting == pipeline::Mounting::eye_in_hand
                         ? "then give each stop's robot position (X Y Z, mm, as the controller shows it)"
                         : "as often as you like (the sensor and the board stay where they are), then `touches`");
}

/// An assist.log read back: its setup's text, the options it recorded, and its events in order
/// ("capture" or "input", with the rest of the line).
struct AssistLog {
  std::string setup_text;
  pipeline::AssistOptions options;
  std::vector<std::pair<std::string, std::string>> events;
};

/// `log_file` read back; nullopt, said, when it is missing or damaged.
std::optional<AssistLog> readAssistLog(const fs::path& log_file) {
  std::ifstream log(log_file);
  if (!log) {
    std::cerr << "error: " << log_file.string() << ": not found; --replay plays the log a session wrote into DIR\n";
    return std::nullopt;
  }
  std::string line;
  std::getline(log, line);
  if (line != kLogFormat) {
    std::cerr << "error: " << log_file.string() << ": not a gantrycal assist log (its first line is not '" << kLogFormat
              << "')\n";
    return std::nullopt;
  }
  AssistLog out;
  pipeline::AssistOptions& options = out.options;
  while (std::getline(log, line)) {
    const std::size_t tab = line.find('\t');
    const std::string key = line.substr(0, tab);
    const std::string value = tab == std::string::npos ? "" : line.substr(tab + 1);
    if (key == "setup") {
      out.setup_text += value + "\n";
    } else if (key == "target_mm" || key == "checks" || key == "contacts") {
      char* end = nullptr;
      const double v = std::strtod(value.c_str(), &end);
      const bool count = key != "target_mm";
      const int least = key == "checks" ? 0 : 1, most = key == "checks" ? 50 : pipeline::kMaxContactsAdvised;
      const bool fits = count ? v == std::floor(v) && v >= least && v <= most : v > 0;
      if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v) || !fits) {
        std::cerr << "error: " << log_file.string() << ": '" << line << "': " << key
                  << (count ? fmt::format(" is a whole number {}-{}", least, most) : std::string(" is a length above 0, mm"))
                  << "; the log is damaged (a session writes it, nothing else should)\n";
        return std::nullopt;
      }
      if (key == "checks") {
        options.checks_wanted = static_cast<int>(v);
      } else if (key == "contacts") {
        options.contacts_wanted = static_cast<int>(v);
      } else {
        options.target_mm = v;
      }
    } else if (key == "travel") {
      std::string why;
      options.travel = pipeline::parseTravel(value, &why);
      if (!options.travel) {
        std::cerr << "error: " << log_file.string() << ": travel " << why
                  << "; the log is damaged (a session writes it, nothing else should)\n";
        return std::nullopt;
      }
    } else if (key == "capture" || key == "input") {
      out.events.emplace_back(key, value);
    } else {
      std::cerr << "error: " << log_file.string() << ": '" << line << "': not a line of a gantrycal assist log "
                << "(setup, target_mm, checks, contacts, travel, capture, input); the log is damaged\n";
      return std::nullopt;
    }
  }
  return out;
}

/// A capture line of the log (ID, cloud or depth, FILE, IMAGE or -, the files' sizes) given to
/// `session` again, its files read as they are now; false, said, when the line is damaged, the
/// files are not the ones the session read, or the session refuses the capture.
bool replayCapture(pipeline::AssistSession& session, const fs::path& dir, const fs::path& log_file,
                   const std::string& value) {
  std::vector<std::string> f;
  std::istringstream fields(value);
  for (std::string s; std::getline(fields, s, '\t');) f.push_back(s);
  if (f.size() != 5 || (f[1] != "cloud" && f[1] != "depth")) {
    std::cerr << "error: " << log_file.string() << ": a capture line is ID, cloud or depth, FILE, IMAGE or -, "
              << "the files' sizes, separated by tabs; got '" << value << "'\n";
    return false;
  }
  pipeline::CaptureSpec spec;
  spec.id = f[0];
  (f[1] == "depth" ? spec.depth.emplace() : spec.cloud) = dir / f[2];
  if (f[3] != "-") spec.image = dir / f[3];
  // The replay reads the files as they are now: the session's own, or it cannot say the same.
  if (const std::string now = fileSizes(spec); now != f[4]) {
    std::cerr << "error: replaying " << log_file.string() << ": capture '" << spec.id << "' is not the file the "
              << "session read (" << f[4] << " bytes then, " << now << " now): the replay cannot reproduce it\n";
    return false;
  }
  std::string error;
  if (!session.addCapture(spec, &error)) {
    std::cerr << "error: replaying " << log_file.string() << ": " << error << "\n";
    return false;
  }
  return true;
}

/// Whether the replay said what the session did (DIR/assist.txt), line by line; the first
/// difference said.
bool sameAsTranscript(const fs::path& dir, const std::vector<std::string>& said) {
  std::vector<std::string> before;
  std::ifstream transcript(dir / "assist.txt");
  for (std::string l; std::getline(transcript, l);) before.push_back(l);
  for (std::size_t i = 0; i < std::max(before.size(), said.size()); ++i) {
    const std::string a = i < before.size() ? before[i] : "(nothing)";
    const std::string b = i < said.size() ? said[i] : "(nothing)";
    if (a != b) {
      std::cerr << "replay: line " << i + 1 << " differs from the session's (assist.txt):\n  session: " << a
                << "\n  replay:  " << b << "\n";
      return false;
    }
  }
  return true;
}

int replaySession(const fs::path& dir) {
  const fs::path log_file = dir / "assist.log";
  std::optional<AssistLog> log = readAssistLog(log_file);
  if (!log) return kExitBadInput;
  const fs::path out = dir / "replay";
  pipeline::Dataset setup;
  try {
    fs::create_directories(out);
    pipeline::writeFileAtomically(out / "setup.yaml", log->setup_text);
    setup = pipeline::loadSetup(out / "setup.yaml");
  } catch (const std::exception& e) {
    std::cerr << "error: " << log_file.string() << ": its setup: " << e.what() << "\n";
    return kExitBadInput;
  }
  log->options.picture_dir = out;
  std::vector<std::string> said;
  const auto say = sayer(said, nullptr);
  say(introLine(setup));
  pipeline::AssistSession session(setup, pipeline::PipelineConfig{}, log->options, say);
  for (const auto& [kind, value] : log->events) {
    if (kind == "input") {
      session.apply(pipeline::parseAssistInput(value, setup.board));
    } else if (!replayCapture(session, dir, log_file, value)) {
      return kExitBadInput;
    }
  }
  const int code = finishSession(session, out, say);
  if (!sameAsTranscript(dir, said)) return kExitNotPossible;
  if (session.phase() != pipeline::AssistSession::Phase::finished) {
    std::cout << "replay: the same " << said.size() << " lines as the session said (assist.txt); the session did not "
              << "finish (no `done` after the touches), so nothing was written\n";
    return kExitNotPossible;
  }
  std::cout << "replay: the same " << said.size() << " lines as the session said (assist.txt); its dataset.yaml and "
            << "result are in " << out.string() << "\n";
  return code;
}

/// The --setup file, checked, and its text (the log records it); false, said, when it is not given or refused.
bool readSetupArg(const std::string& file, pipeline::Dataset& setup, std::string& setup_text) {
  if (file.empty()) {
    std::cerr << "error: --setup FILE is needed: the board, the sensor and the mounting, as dataset.yaml writes them "
                 "but without captures and touches (docs/assist.md)\n";
    return false;
  }
  try {
    setup = pipeline::loadSetup(file);
    setup_text = pipeline::readFile(file);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return false;
  }
  return true;
}

/// DIR made when missing; false, said, when it is no folder or holds a session or a dataset.yaml already.
bool prepareFolder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) {
    std::cerr << "error: " << dir.string() << ": not a folder, and it cannot be made one; give the folder the sensor's "
              << "software writes its captures to\n";
    return false;
  }
  if (fs::exists(dir / "assist.log", ec)) {
    std::cerr << "error: " << (dir / "assist.log").string() << " exists: " << dir.string()
              << " holds a session already; replay it with `gantrycal assist " << dir.string()
              << " --replay`, or start a new session in an empty folder\n";
    return false;
  }
  if (fs::exists(dir / "dataset.yaml", ec)) {
    std::cerr << "error: " << (dir / "dataset.yaml").string() << " exists: the session would write its own there; "
              << "calibrate that dataset with `gantrycal calibrate " << dir.string()
              << "`, or start the session in a folder without one\n";
    return false;
  }
  return true;
}

/// The log's first lines: its format, the setup, and the options --replay needs.
void writeLogHeader(std::ofstream& log, const std::string& setup_text, const AssistArgs& args,
                    const std::optional<pipeline::TravelLimits>& travel) {
  log << kLogFormat << "\n";
  std::istringstream setup_lines(setup_text);
  for (std::string l; std::getline(setup_lines, l);) log << "setup\t" << l << "\n";
  log << "target_mm\t" << fmt::format("{}", args.target_mm) << "\nchecks\t" << args.checks << "\ncontacts\t"
      << args.contacts << "\n";
  if (travel) log << "travel\t" << pipeline::toString(*travel) << "\n";
  log << std::flush;
}

using Clock = std::chrono::steady_clock;

/// A live session's loop: what it watches, reads and writes, and its state from one look to the next.
struct LiveLoop {
  LiveLoop(const fs::path& dir, const pipeline::Dataset& setup, std::ofstream& log, pipeline::AssistSession& session,
           pipeline::CaptureFolderWatcher& watcher, LineSource& source)
      : dir(dir), setup(setup), log(log), session(session), watcher(watcher), source(source) {}

  bool over() const {
    return session.phase() == pipeline::AssistSession::Phase::finished ||
           session.phase() == pipeline::AssistSession::Phase::quit;
  }

  const fs::path& dir;
  const pipeline::Dataset& setup;
  std::ofstream& log;
  pipeline::AssistSession& session;
  pipeline::CaptureFolderWatcher& watcher;
  LineSource& source;
  std::vector<std::string> queue;  // input lines not applied yet
  std::map<std::string, std::string> unreadable;  // capture id -> the error last said
  std::set<std::string> held;  // lines said to be held
  bool end_told = false;
  std::string prompted;
  Clock::time_point last_event = Clock::now();
};

/// The captures the watcher found since the last look, given to the session and logged; one that
/// cannot be read yet is said (again only when its error changes) and read again once its files change.
void addNewCaptures(LiveLoop& loop) {
  std::vector<std::string> rewritten;
  for (const auto& spec : loop.watcher.poll(&rewritten)) {
    std::string error;
    if (!loop.session.addCapture(spec, &error)) {
      if (loop.unreadable[spec.id] != error) {
        std::cerr << "waiting: capture '" << spec.id << "' cannot be read yet (" << oneLine(error)
                  << "); it is read again once its files change\n";
      }
      loop.unreadable[spec.id] = error;
      loop.watcher.retry(spec.id);
      continue;
    }
    loop.unreadable.erase(spec.id);
    const auto files = pipeline::CaptureFolderWatcher::fileNames(spec, loop.dir);
    loop.log << "capture\t" << spec.id << "\t" << (spec.depth ? "depth" : "cloud") << "\t" << files[0] << "\t"
             << (files.size() > 1 ? files[1] : "-") << "\t" << fileSizes(spec) << "\n"
             << std::flush;
    loop.last_event = Clock::now();
  }
  for (const auto& id : rewritten) {
    std::cerr << "warning: capture '" << id << "' changed after it was read: the change is not used (a capture is "
              << "read once; let the sensor's software write each capture under a new name)\n";
  }
}

/// The whole input lines that arrived (waiting up to `wait_ms` for standard input), queued.
void queueInputLines(LiveLoop& loop, int wait_ms) {
  for (auto& l : loop.source.read(wait_ms)) {
    loop.queue.push_back(oneLine(l));
    loop.last_event = Clock::now();
  }
}

/// The queued lines in order, except that a line held (it waits for a capture, or for the captures the
/// touches need) holds back only the lines that must follow it: positions wait for positions;
/// the touches and `done` for each other and for the positions before them (a position given
/// ahead names a capture still to come), while a position after a `done` typed too early goes
/// on; every other line (quit, drop, robot ID, untouch, a mistyped line) is applied at once.
/// The log records the order they were applied in.
void applyQueuedLines(LiveLoop& loop) {
  std::vector<std::string>& queue = loop.queue;
  pipeline::AssistSession& session = loop.session;
  // A capture that could not be read yet may be the one the next position is for.
  bool positions_held = !loop.unreadable.empty(), touches_held = false;
  for (auto it = queue.begin(); it != queue.end();) {
    const pipeline::AssistInput in = pipeline::parseAssistInput(*it, loop.setup.board);
    using K = pipeline::AssistInput::Kind;
    // robot ID and drop may name a capture still to come; untouch a touch still held.
    const bool position = in.kind == K::robot || in.kind == K::skip || in.kind == K::robot_for || in.kind == K::drop;
    const bool touch = in.kind == K::touches || in.kind == K::done || in.kind == K::contact ||
                       in.kind == K::check || in.kind == K::untouch;
    std::string waits = session.waitsFor(in);
    if (waits.empty() && position && positions_held && !loop.unreadable.empty()) {
      waits = "capture '" + loop.unreadable.begin()->first + "', which cannot be read yet";
    }
    if ((position && positions_held) || (touch && (touches_held || positions_held)) || !waits.empty()) {
      positions_held = positions_held || position;
      touches_held = touches_held || touch;
      if (!waits.empty() && loop.held.insert(*it).second) {
        std::cout << "held: '" << *it << "' waits for " << waits << std::endl;
      }
      ++it;
      continue;
    }
    if (in.kind != K::empty) loop.log << "input\t" << *it << "\n" << std::flush;
    session.apply(in);
    loop.held.erase(*it);
    it = queue.erase(it);
    if (loop.over()) {
      if (!queue.empty()) {
        std::cerr << "note: " << queue.size() << " line" << (queue.size() == 1 ? "" : "s")
                  << " after the session's end not used (the first: '" << queue.front() << "')\n";
      }
      break;
    }
    // What was held may be ready now: look from the front again.
    it = queue.begin();
    positions_held = touches_held = false;
  }
}

/// Typed input: the prompt for the robot position the session waits for (unless one is queued), and
/// a note when the input ended with lines waiting. False, said, when it ended before the session was done.
bool promptForInput(LiveLoop& loop) {
  const std::vector<std::string>& queue = loop.queue;
  const LineSource& source = loop.source;
  const bool position_queued = std::any_of(queue.begin(), queue.end(), [&](const std::string& l) {
    const auto kind = pipeline::parseAssistInput(l, loop.setup.board).kind;
    return kind == pipeline::AssistInput::Kind::robot || kind == pipeline::AssistInput::Kind::skip;
  });
  if (source.fromStdin() && source.ended() && !queue.empty() && !loop.end_told) {
    std::cerr << "note: the input ended with " << queue.size() << " line" << (queue.size() == 1 ? "" : "s")
              << " waiting (the first: '" << queue.front() << "'); the session goes on as captures come (--timeout "
              << "or Ctrl-C ends it)\n";
    loop.end_told = true;
  }
  if (source.fromStdin() && !position_queued) {
    const auto waiting = loop.session.waitingFor();
    if (waiting && *waiting != loop.prompted) {
      std::cout << "robot position of capture '" << *waiting << "' (X Y Z, mm, as the controller shows it; or skip):"
                << std::endl;
      loop.prompted = *waiting;
    }
    if (source.ended() && queue.empty() && loop.session.phase() != pipeline::AssistSession::Phase::finished) {
      std::cerr << "error: the input ended before the session was done (`done` after the touches): nothing was "
                   "written; the session so far is in "
                << (loop.dir / "assist.log").string() << "\n";
      return false;
    }
  }
  return true;
}

/// True, said, when nothing happened (no capture, no input line) for `timeout_s` seconds (0: never).
bool timedOut(const LiveLoop& loop, double timeout_s) {
  if (timeout_s > 0.0 && std::chrono::duration<double>(Clock::now() - loop.last_event).count() > timeout_s) {
    std::cerr << "error: nothing happened for " << timeout_s << " s (--timeout): stopped; nothing was written; "
              << "the session so far is in " << (loop.dir / "assist.log").string() << "\n";
    return true;
  }
  return false;
}

int runAssist(const AssistArgs& args) {
  const fs::path dir(args.dir);
  if (args.replay) {
    if (!args.setup.empty() || !args.input.empty()) {
      std::cerr << "error: --replay takes its setup and its input from DIR/assist.log; give no --setup or --input "
                   "with it\n";
      return kExitBadInput;
    }
    return replaySession(dir);
  }
  pipeline::Dataset setup;
  std::string setup_text;
  if (!readSetupArg(args.setup, setup, setup_text)) return kExitBadInput;
  std::optional<pipeline::TravelLimits> travel;
  if (!args.travel.empty()) {
    std::string why;
    travel = pipeline::parseTravel(args.travel, &why);
    if (!travel) {
      std::cerr << "error: --travel " << why << "\n";
      return kExitBadInput;
    }
  }
  if (!prepareFolder(dir)) return kExitBadInput;
  std::ofstream log(dir / "assist.log");
  std::ofstream transcript_file(dir / "assist.txt");
  if (!log || !transcript_file) {
    std::cerr << "error: " << dir.string() << ": cannot write assist.log there; give a folder you can write to\n";
    return kExitBadInput;
  }
  writeLogHeader(log, setup_text, args, travel);

  pipeline::AssistOptions options;
  options.target_mm = args.target_mm;
  options.checks_wanted = args.checks;
  options.contacts_wanted = args.contacts;
  options.travel = travel;
  options.picture_dir = dir / "assist";
  std::vector<std::string> said;
  const auto say = sayer(said, &transcript_file);
  say(introLine(setup));
  pipeline::AssistSession session(setup, pipeline::PipelineConfig{}, options, say);
  pipeline::CaptureFolderWatcher watcher(dir, setup.depth_mm_per_unit && setup.intrinsics);
  LineSource source(args.input);
  LiveLoop loop(dir, setup, log, session, watcher, source);
  while (!loop.over()) {
    addNewCaptures(loop);
    queueInputLines(loop, args.poll_ms);
    applyQueuedLines(loop);
    if (!promptForInput(loop)) return kExitNotPossible;
    if (timedOut(loop, args.timeout_s)) return kExitNotPossible;
  }
  if (session.phase() == pipeline::AssistSession::Phase::quit) return kExitNotPossible;
  return finishSession(session, dir, say);
}

}  // namespace

Command addAssistCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "assist",
      "The capture assistant at the cell: watches DIR, where the sensor's software writes its captures; after\n"
      "each capture (and its robot position) it says what the sensor saw, whether the position agrees, and the\n"
      "next move to make; then which markers to touch, checking each touch; at the end it writes DIR/dataset.yaml\n"
      "and calibrates it into DIR/result. Input lines (typed, or appended to --input FILE): X Y Z | robot ID X Y Z\n"
      "| skip | drop ID | touches | contact ROW COL X Y Z | check ROW COL X Y Z | done | quit (docs/assist.md).\n"
      "Every event goes to DIR/assist.log; --replay plays it again and compares with what the session said.\n"
      "Examples:\n"
      "  gantrycal assist /data/cell3/captures --setup cell3-setup.yaml\n"
      "  gantrycal assist /data/cell3/captures --setup cell3-setup.yaml --input /data/cell3/robot.txt\n"
      "  gantrycal assist /data/cell3/captures --replay");
  auto args = std::make_shared<AssistArgs>();
  cmd->add_option("DIR", args->dir, "The folder the sensor's software writes the captures to")->required();
  cmd->add_option("--setup", args->setup,
                  "The board, sensor and mounting: dataset.yaml's keys without captures and touches");
  cmd->add_option("--input", args->input,
                  "Read the input lines from this file as they are appended (default: typed at the prompt)");
  cmd->add_option("--target", args->target_mm,
                  "The calibration's predicted error on the board (RMS over its markers, rotation and translation "
                  "with the contacts advised) at which the captures are enough, mm (default 0.05)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--checks", args->checks, "Markers advised as checks (default 4)")->check(CLI::Range(0, 50));
  cmd->add_option("--contacts", args->contacts,
                  "Markers advised as contacts (default 2; eye_to_hand: at least 3); the predicted error counts them")
      ->check(CLI::Range(1, pipeline::kMaxContactsAdvised));
  cmd->add_option("--travel", args->travel,
                  "The gantry's travel, XMIN:XMAX,YMIN:YMAX,ZMIN:ZMAX in mm as the controller shows them: the moves "
                  "advised stay within it (default: not known); with a negative XMIN write --travel=-100:0,...");
  cmd->add_option("--poll-ms", args->poll_ms, "How often the folder and the input are looked at, ms (default 250)")
      ->check(CLI::Range(10, 5000));
  cmd->add_option("--timeout", args->timeout_s,
                  "Stop (exit 1, nothing written) after this many seconds without a capture or an input line "
                  "(default: wait for ever)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--replay", args->replay,
                "Play DIR/assist.log again (into DIR/replay) and compare with what the session said (DIR/assist.txt)");
  auto run = [args]() -> int { return runAssist(*args); };
  return {cmd, run};
}

}  // namespace gantrycal::app
