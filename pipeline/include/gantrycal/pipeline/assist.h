#pragma once
// The capture assistant (`gantrycal assist`, docs/assist.md; issue 28): a capture session at the
// cell, one capture and one typed (or appended) line at a time. After every capture it says what
// the sensor saw and whether the robot's position agrees with it; from the second on, the next
// move to make (calib/eye_in_hand/next_move.h) with the uncertainty it is predicted to leave;
// then which markers to touch, each touch checked as it comes; at the end the dataset.yaml of
// the session (docs/dataset-format.md).
//
// The session is a function of its events (captures read, lines given) only, in order: the
// command line's folder watcher and input reader feed it, and its log replays it.
#include <gantrycal/calib/eye_in_hand/next_move.h>
#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/runner.h>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// The gantry's travel, in the controller's axes as it shows them (robot_axes), mm.
struct TravelLimits {
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_mm = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& controller_mm) const {
    return (controller_mm.array() >= min_mm.array()).all() && (controller_mm.array() <= max_mm.array()).all();
  }
};

/// Travel limits as `--travel` gives them: "XMIN:XMAX,YMIN:YMAX,ZMIN:ZMAX" (mm, controller axes,
/// each minimum below its maximum); nullopt with `error` saying what is wrong.
std::optional<TravelLimits> parseTravel(const std::string& text, std::string* error);
/// The inverse of parseTravel (what the log records).
std::string toString(const TravelLimits& travel);

/// The most contacts the assistant advises (`--contacts`).
inline constexpr int kMaxContactsAdvised = 20;

struct AssistOptions {
  /// The calibration's predicted error on the board at which the captures are enough, mm: the RMS
  /// over the first capture's markers of the 1-sigma error the calibration would put on each,
  /// rotation and translation, with the contacts advised (contacts_wanted, the noise's contact
  /// prior; calib::NextMoveOptions::planned_contact_markers): "target reached" (with moves in
  /// three directions).
  double target_mm = 0.05;
  int contacts_wanted = 2;  ///< markers advised as contacts (eye_to_hand: at least 3)
  int checks_wanted = 4;    ///< markers advised as checks
  /// Where the reference capture's annotated picture is written (reference.png): the markers'
  /// indices to touch. Empty: none written.
  std::filesystem::path picture_dir;
  /// The moves advised keep the robot inside these (unset: no limit known; the line gives the
  /// target position to check).
  std::optional<TravelLimits> travel;
};

/// One line of the session's input, typed at the prompt or appended to the input file
/// (docs/assist.md, "Input"). Positions are in the controller's axes, as it shows them.
struct AssistInput {
  enum class Kind {
    empty,      ///< blank or a comment (#)
    robot,      ///< "X Y Z" or "robot X Y Z": the next capture's robot position
    robot_for,  ///< "robot ID X Y Z": corrects capture ID's position
    skip,       ///< "skip": the next capture has no position (left out)
    drop,       ///< "drop ID": leaves capture ID out
    touches,    ///< "touches": the captures are done, the touches follow
    contact,    ///< "contact ROW COL X Y Z" (ChArUco: "contact ID X Y Z")
    check,      ///< "check ROW COL X Y Z"
    untouch,    ///< "untouch ROW COL" (ChArUco: "untouch ID"): takes that marker's touch back
    done,       ///< "done": the captures (then the touches) are done
    quit,       ///< "quit": ends without writing anything
    invalid     ///< anything else: `error` says what the line should be
  };
  Kind kind = Kind::empty;
  Eigen::Vector3d mm = Eigen::Vector3d::Zero();
  std::string capture;
  MarkerRef marker;
  std::string error;
};

/// Parses one input line (the board gives the markers' form: row and column, or a ChArUco id).
AssistInput parseAssistInput(const std::string& line, const Board& board);

class AssistSession {
 public:
  enum class Phase { captures, touches, finished, quit };
  using Say = std::function<void(const std::string&)>;

  /// `setup`: the board, sensor and mounting (loadSetup); `say` receives every line the
  /// assistant has to say, in order.
  AssistSession(Dataset setup, PipelineConfig config, AssistOptions options, Say say);

  /// A capture whose files are complete: runs the capture stages on it and says what it shows
  /// (eye_to_hand at once; eye_in_hand once its robot position is given). Returns false, saying
  /// nothing, when its files cannot be read (refusal capture_unreadable; `*error` receives why):
  /// the caller waits for them to change and offers it again. Any other failure is said, and the
  /// capture left out (its robot position is still taken, so the positions stay paired).
  bool addCapture(const CaptureSpec& spec, std::string* error = nullptr);

  /// Whether `input` can be applied now: a robot position (or skip) needs a capture waiting for
  /// it; "done"/"touches"/a touch wait while a capture waits for its position and until the
  /// captures can give the touches' solve (eye_in_hand: 3 kept, moves in two directions;
  /// eye_to_hand: 1). Everything else is ready at once.
  bool ready(const AssistInput& input) const;
  /// What `input` waits for when it is not ready (for the caller to say), empty when ready.
  std::string waitsFor(const AssistInput& input) const;
  void apply(const AssistInput& input);

  Phase phase() const { return phase_; }
  /// The capture waiting for its robot position, when one is.
  std::optional<std::string> waitingFor() const;

  /// The dataset of the session (the captures kept, their positions, the touches), ready for
  /// saveDataset once the phase is finished.
  Dataset dataset() const;

  /// The results of the captures so far, in the order they came.
  const std::vector<CaptureResult>& captures() const { return results_; }

 private:
  struct Stop {
    CaptureSpec spec;
    CaptureResult result;
    bool positioned = false;  ///< its robot position is given, or skipped (eye_to_hand: always)
    bool skipped = false;     ///< `skip`: no position (a later `robot ID` gives one)
    bool dropped = false;     ///< `drop ID`
  };
  struct Touch {
    bool contact = true;
    TouchEntry entry;
  };

  void sayCapture(std::size_t stop);
  void checkStops();
  void adviseNextMove();
  void startTouches();
  void checkTouch(bool contact, const MarkerRef& marker, const Eigen::Vector3d& controller_mm);
  void finish();
  std::vector<std::size_t> keptStops() const;
  Dataset datasetOf(const std::vector<std::size_t>& stops) const;
  /// A marker's base position as the captures put it (eye_in_hand: with the rotation so far and
  /// the translation the accepted touches give; eye_to_hand: the touches' fit). nullopt when it
  /// cannot be predicted yet or the marker was seen in no capture.
  std::optional<Eigen::Vector3d> predictTouch(int marker, const std::optional<Eigen::Matrix3d>& rotation) const;
  bool touchesCanStart(std::string* why = nullptr) const;
  std::optional<Eigen::Vector3d> sensorPosition(int marker, std::size_t* stop = nullptr) const;
  std::optional<Eigen::Matrix3d> rotationSoFar() const;
  /// The markers to touch, seen in the reference capture (the first kept), farthest apart first:
  /// the first contactsAdvised() of them as contacts, then the checks.
  std::vector<int> touchOrder() const;
  int contactsAdvised() const;
  /// With one move the rotation about it is open: a guess good enough to plan with (the move seen,
  /// the board's normal as base +Z); nullopt without a move or a shared marker.
  std::optional<Eigen::Matrix3d> oneMoveRotationGuess(const Dataset& ds, const std::vector<CaptureResult>& rs) const;
  /// The planner's candidates and what it values them by: lengths within the first capture's view,
  /// the first capture's markers as the working points, the contacts touchOrder advises, moves that
  /// keep the board in view (with `rotation`) and the robot within options_.travel.
  calib::NextMoveOptions moveOptions(const Dataset& ds, const CaptureResult& first, double view, double distance_mm,
                                     const Eigen::Matrix3d& rotation) const;
  /// The plan's line: the move advised with the predicted errors, the target reached, or no move.
  void sayPlan(const calib::NextMovePlan& plan, const calib::NextMoveOptions& options, const Dataset& ds);

  Dataset setup_;
  PipelineConfig config_;
  AssistOptions options_;
  Say say_;
  Phase phase_ = Phase::captures;
  std::vector<Stop> stops_;
  std::vector<CaptureResult> results_;
  std::vector<Touch> touches_;
  std::vector<int> advised_;  ///< markers advised to touch, contacts first
};

/// The files of the capture folder a session watches (docs/assist.md, "The folder"): a capture is
/// a cloud (.pcd, .ply) with, when there, an image of the same stem (.png, .jpg, .jpeg, .bmp,
/// .tif, .tiff), or a depth map NAME_depth.(png|tif|tiff) or NAME.depth.(png|...) with its image
/// NAME_image.(png|...) or NAME.(png|...).
/// A capture is offered once every one of its files is non-empty and kept its size and
/// modification time over two polls and for `settle_ms` at least; a file still being written is
/// never read (one whose writer stalled longer, and so cannot be read, is offered again once it
/// changes).
class CaptureFolderWatcher {
 public:
  explicit CaptureFolderWatcher(std::filesystem::path dir, bool depth_maps = false, int settle_ms = 500);
  /// Looks at the folder once; returns the captures complete since the last look, by name.
  /// `rewritten` receives the ids of captures offered before whose files changed since (a
  /// capture is read once: those are not offered again).
  std::vector<CaptureSpec> poll(std::vector<std::string>* rewritten = nullptr);
  /// Offers `id` again once one of its files changes (its files could not be read).
  void retry(const std::string& id);
  /// The files of a capture (relative to the folder), as CaptureSpec names them.
  static std::vector<std::string> fileNames(const CaptureSpec& spec, const std::filesystem::path& dir);

 private:
  struct FileState {
    std::uintmax_t size = 0;
    std::int64_t mtime = 0;
    int steady = 0;  ///< polls it kept its size and time
  };
  std::filesystem::path dir_;
  bool depth_maps_;
  int settle_ms_;
  std::map<std::string, FileState> files_;
  std::map<std::string, std::uint64_t> offered_;  ///< capture id -> the files' state when offered
  std::map<std::string, std::uint64_t> retry_;    ///< ids to offer again once changed
  std::map<std::string, std::uint64_t> told_;     ///< rewritten ids already returned, with that state
};

}  // namespace gantrycal::pipeline
