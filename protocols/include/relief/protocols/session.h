// The display-free session engine: everything an experiment run does except
// drawing and timing. `relief simulate` drives it headless; the full-screen
// runner (`relief run`) drives it with a window.
//
//   SessionOpen open = Session::Open(protocol, options);   // new or resume
//   Session& s = *open.session;
//   for (Event e = s.Next(); e.kind != EventKind::kFinished; e = s.Next()) {
//     switch (e.kind) {
//       case EventKind::kInstructions:  // show e.text, wait for a key
//       case EventKind::kBreak:         // show e.text, wait for a key
//         break;
//       case EventKind::kTrial:         // present e.trial->Interval(0/1) for
//         ...                           // e.trial->timing, collect the key
//         s.Record(response);           // appended + fsynced before return
//     }
//   }
//   // on Esc + quit: s.Quit();
//
// One process at a time: Open() takes an exclusive lock on the session
// (DATA/sub-<observer>/.ses-<n>.lock, flock) before it reads or writes
// anything of it, and the Session holds it until it is destroyed, so every
// read-modify-write of the session's files happens under it and a second
// process on the same session waits for it or is refused.
//
// Crash safety: a new session is staged in a hidden folder and renamed into
// place whole; each recorded trial is one line appended to the log and
// fsynced before Record() returns (LogSync::kEveryTrial; simulated sessions
// may sync per block instead, see LogSync); the session JSON is replaced
// atomically.
// A session killed at any moment can be resumed: the log is re-read (a torn
// last line is dropped), the saved trial list reloaded, every logged trial
// checked against it and replayed into the staircases, and the run goes on
// from the next trial. Resuming refuses when the protocol file changed.
//
// The data folder is kept a BIDS dataset (dataset.h): Open() refuses
// malformed dataset files before it writes anything, and brings them up to
// date once the session exists.
#ifndef RELIEF_PROTOCOLS_SESSION_H_
#define RELIEF_PROTOCOLS_SESSION_H_

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relief/base/status.h"
#include "relief/protocols/data_log.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/trial.h"
#include "relief/protocols/trial_list.h"

namespace relief::protocols {

struct SessionOptions {
  std::string data_dir = "data";
  /// BIDS subject label, [A-Za-z0-9]+ (e.g. "sim01", "p07").
  std::string observer;
  /// Session number >= 1. Default: the next free number for the observer
  /// (new sessions) or its latest session of the protocol's task (resume).
  std::optional<int> session;
  bool resume = false;
  /// Provenance, written to the session JSON.
  std::string software_version = "unknown";
  /// The command line, for the dataset's GeneratedBy (dataset.h); "" when
  /// unknown.
  std::string command_line;
  /// A simulated observer's model spec; "" for a person. A session resumes
  /// only with the model it began with.
  std::string observer_model;
  std::string renderer = "n/a";  // GL renderer string, per run
  std::string screen = "n/a";    // screen description, per run
  /// The refresh rate trial frames are computed for (measured by the
  /// runner, Hz); default: the protocol's display.refresh_hz.
  std::optional<double> refresh_hz;
  /// The `timing` of this run's log rows and run entry: "synchronized",
  /// "approximate" or "unchecked" from relief run, "nominal" (nothing was
  /// shown) from relief simulate.
  std::string timing = "nominal";
  /// How long Open() waits for another process to release the session's
  /// log (one just killed may take a moment), in milliseconds, >= 0.
  int lock_wait_ms = 3000;
  /// With `resume`: begin the session if it does not exist yet. The check
  /// is made under the session's lock, so two processes that both "resume
  /// or begin" one session never both begin it.
  bool create_if_missing = false;
  /// When logged trials reach the disk.
  enum class LogSync {
    /// Each trial is fsynced before Record() returns (a person's responses
    /// cannot be asked for again).
    kEveryTrial,
    /// Trials are written at once but fsynced at the end of each block and
    /// of the run (before the session JSON says so). Only for observers
    /// whose responses are a function of the seed and the trial (simulated
    /// ones): a crash of the machine can lose the unsynced rows of the
    /// current block, and resuming regenerates exactly those rows. A killed
    /// process loses nothing (written rows are in the kernel's hands).
    kEveryBlock,
  };
  LogSync log_sync = LogSync::kEveryTrial;
  bool IsValid(std::string* why) const;
};

enum class EventKind { kInstructions, kBreak, kTrial, kFinished };

struct Event {
  EventKind kind = EventKind::kFinished;
  std::string text;            // screens: what to show
  std::optional<Trial> trial;  // kTrial
  int trials_done = 0;         // trials logged so far (progress)
  int trials_planned = 0;      // slots in the trial list (staircases that end
                               // early leave theirs unused)
  std::string error;  // kFinished: non-empty if the session JSON could not
                      // be written
};

/// What the runner measured on the pending trial.
struct Response {
  std::optional<std::string> key;         // nullopt: no response before timeout
  std::optional<double> response_time_s;  // from the last interval's onset
  double onset_s = 0;  // first interval's onset, from the run's start
  int dropped_frames = 0;
  std::optional<double> test_contrast;  // when the stimuli were measured
  std::optional<double> reference_contrast;
};

class Session;

struct SessionOpen {
  std::unique_ptr<Session> session;
  std::string error;  // when session is null: one line, what is wrong
  /// When session is null: kInvalidInput (bad options, an existing session
  /// without resume, nothing to resume, a changed protocol or model, a log
  /// that contradicts its trial list) or kIoError (a folder or file that
  /// cannot be written, the session in use by another process).
  StatusCode code = StatusCode::kOk;
  /// Resume found session `session_number` already complete (`error` says
  /// so).
  bool already_complete = false;
  int session_number = 0;
};

class Session {
 public:
  /// Begins a new session, or resumes one (options.resume). `protocol` is
  /// copied. Errors (bad options, an existing session without resume,
  /// nothing to resume, a changed protocol or model, a log that does not
  /// match its trial list, unwritable folders) come back in `error`.
  static SessionOpen Open(const Protocol& protocol,
                          const SessionOptions& options);

  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// The next thing to do. Screens come once each; a kTrial event is
  /// repeated until Record() answers it; kFinished (after the last trial,
  /// also marks the session completed) repeats for ever.
  Event Next();

  /// Answers the pending trial: maps the key to chose_test, appends the log
  /// line, fsyncs it (kEveryBlock: at the end of its block), and updates
  /// the staircases. Returns "" or an error (no pending trial, a key that
  /// is not a response key, a write error); on error nothing is logged and
  /// the trial stays pending, except that a failed fsync at the end of a
  /// block is reported after the trial was booked.
  std::string Record(const Response& response);

  /// Ends the run early (Esc + quit): the session JSON says "quit" and the
  /// session can be resumed. Returns "" or a write error.
  std::string Quit();

  /// Sets `key` of this run's entry in the session JSON to the JSON value
  /// `json` (e.g. the sync test's figures) and rewrites the file
  /// atomically. Invalid input when `json` does not parse; an I/O error
  /// when the file cannot be written.
  Status AnnotateRun(const std::string& key, const std::string& json);

  const Protocol& protocol() const;
  const TrialList& trial_list() const;
  const SessionPaths& paths() const;
  int session_number() const;
  /// 1 for the run that began the session, +1 per resume.
  int run() const;
  int trials_done() const;
  /// Trials logged by earlier runs (replayed on resume).
  int trials_replayed() const;
  bool finished() const;

 private:
  struct State;
  explicit Session(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// Session numbers of `observer` under `data_dir` (folders ses-N), sorted;
/// with `task`, only the sessions that hold that task's session file. New
/// sessions take the next number after all of them (sessions are numbered
/// per observer, across tasks); resume defaults to the latest of the task.
std::vector<int> ExistingSessions(const std::string& data_dir,
                                  const std::string& observer,
                                  const std::string& task = "");

/// Whether session `session` of `observer` is marked completed.
bool SessionCompleted(const std::string& data_dir, const std::string& observer,
                      int session, const std::string& task);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_SESSION_H_
