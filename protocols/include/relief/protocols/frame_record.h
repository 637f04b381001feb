// The per-frame record of a session shown on a display (`relief run`): one
// row per buffer swap, beside the trial log as
//
//   DATA/sub-<observer>/ses-<n>/beh/sub-<observer>_ses-<n>_task-<task>_frames.tsv
//
// with the columns
//
//   frame    1-based over the whole session, continued by each resume
//   run      the log's run (1, +1 per resume)
//   time     s from the run's start (the clock of the log's onset) to the
//            moment after the swap returned and the GPU finished (glFinish)
//   missed   refreshes missed before this swap (0 while the swap interval
//            is at most 1.5 refresh periods, else round(interval /
//            period) - 1)
//   trial    the trial shown (the log's trial number), n/a between trials
//   content  what was on screen (FrameContentName)
//
// Rows are buffered and written with one append and an fsync before each
// trial's log line, at each screen and at the end of a run, so that every
// logged trial's frames are on disk before the trial is; a killed run loses
// at most the frames after its last logged trial. A resumed run drops a
// torn last line and goes on numbering after the last frame on disk.
//
// The file is not a BIDS file (the dataset's .bidsignore lists
// `*_frames.tsv`). CheckSessionTiming reads it against the trial log and
// the protocol: durations in frames as the protocol asked, onsets where the
// log says.
#ifndef RELIEF_PROTOCOLS_FRAME_RECORD_H_
#define RELIEF_PROTOCOLS_FRAME_RECORD_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "relief/base/file.h"
#include "relief/base/status.h"
#include "relief/protocols/observers.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/trial.h"

namespace relief::protocols {

/// What a frame showed.
enum class FrameContent {
  kSyncTest,      // "sync_test": the start-up sync test (background only)
  kInstructions,  // "instructions"
  kBreak,         // "break"
  kPause,         // "pause"
  kEnd,           // "end": the end-of-session screen
  kFixation,      // "fixation": a trial's fixation cross
  kSideBySide,    // "side_by_side": both stimuli at once
  kInterval1,     // "interval1": the first stimulus of a sequential trial
  kIsi,           // "isi": the blank between the two intervals
  kInterval2,     // "interval2": the second stimulus
  kBlank,         // "blank": the background after the last interval, until
                  // the response
  kIti,           // "iti": the inter-trial interval, after the trial was
                  // logged
};

/// Every content, in the order above.
const std::vector<FrameContent>& FrameContents();
std::string_view FrameContentName(FrameContent content);
std::optional<FrameContent> ParseFrameContent(std::string_view name);
/// True for side_by_side, interval1 and interval2.
bool ShowsStimulus(FrameContent content);

struct Frame {
  int64_t frame = 0;  // 1-based over the session
  int run = 1;
  double time_s = 0;  // from the run's start
  int missed = 0;
  int trial = 0;  // 0: between trials (n/a)
  FrameContent content = FrameContent::kBlank;
};

/// The header line and one row, each with its newline.
std::string FrameRecordHeader();
std::string FormatFrameRow(const Frame& frame);

/// Parses a record whose every line ends in '\n'. Invalid input naming
/// `path` and the line for a wrong header or a row that does not parse.
Result<std::vector<Frame>> ParseFrameRecord(std::string_view text,
                                            const std::string& path);

/// Appends a session's record durably (see above). Holds an exclusive lock
/// on the file while open.
class FrameRecordWriter {
 public:
  /// A new record at `path` (written with its header; an existing file is
  /// replaced), or with `resume` the existing one continued (created when
  /// missing). I/O errors name the file; a record that does not parse is
  /// invalid input.
  static Result<std::unique_ptr<FrameRecordWriter>> Open(
      const std::string& path, bool resume);

  /// Numbers `frame` (the next number; its `frame` field is ignored),
  /// buffers it and returns its number.
  int64_t Add(Frame frame);
  /// Appends the buffered rows with one write and fsyncs.
  Status Flush();
  /// The last number given (0 before the first frame of a new record).
  int64_t last_frame() const { return last_frame_; }
  const std::string& path() const { return path_; }

 private:
  FrameRecordWriter() = default;
  std::string path_;
  DurableAppender file_;
  std::string pending_;
  int64_t last_frame_ = 0;
};

/// The first and last index (into `frames`) of the frames that showed trial
/// `trial` in run `run` the last time it was presented (an interrupted
/// presentation is shown again from its start), without its ITI frames;
/// nullopt when the record has none.
std::optional<std::pair<size_t, size_t>> LastPresentation(
    const std::vector<Frame>& frames, int run, int trial);

/// Timing figures of one run's frames.
struct RunFrameSummary {
  int run = 0;
  int64_t frames = 0;
  /// 1 / the mean swap interval, and the intervals' standard deviation
  /// (n - 1), over the intervals with no missed refresh; nullopt with
  /// fewer than 2 such intervals.
  std::optional<double> measured_refresh_hz;
  std::optional<double> interval_sd_ms;
  int missed = 0;  // refreshes missed over the whole run
  /// Per trial logged in the run: (trial, refreshes missed while it was
  /// shown: over its last presentation after its first frame, as the log's
  /// dropped_frames counts them).
  std::vector<std::pair<int, int>> dropped_per_trial;
};

/// The summary of run `run` of `frames`; `logged_trials` are the trials
/// the run logged.
RunFrameSummary SummarizeRun(const std::vector<Frame>& frames, int run,
                             const std::vector<int>& logged_trials);
/// The summary as a JSON object (text), for the session file.
std::string RunFrameSummaryJson(const RunFrameSummary& summary);

/// The outcome of CheckSessionTiming.
struct TimingCheck {
  std::string log_tsv, frames_tsv;
  int64_t frames = 0;
  int trials = 0;  // log rows checked
  std::vector<RunFrameSummary> runs;
  std::vector<std::string> runs_timing;  // per run: the log's timing value
  /// One line each, "trial 3 (run 1): fixation 2 frames, the protocol asks
  /// 3"; empty when the record supports the log.
  std::vector<std::string> problems;
  bool ok() const { return problems.empty(); }
  /// A few lines for a person: the record, each run's figures, the verdict
  /// and the first problems.
  std::string Report() const;
};

/// Checks a session's frame record against its trial log `log_tsv`
/// (`..._beh.tsv`; the `_frames.tsv` and `_session.json` beside it are
/// read, and the protocol from the session file): the record is whole
/// (frames numbered 1, 2, ... without gaps, runs in order, times not
/// decreasing within a run); for every logged trial, its last presentation
/// shows fixation, the interval(s) and the blank in order, for the frames
/// the protocol asks at the run's refresh rate (a simulated observer's
/// one-frame waits with realtime=false), the first interval's first frame
/// at exactly the log's onset, and as many missed refreshes as the log's
/// dropped_frames; each trial's ITI as long as asked unless the run ended
/// in it. Invalid input when a file is missing or does not parse.
Result<TimingCheck> CheckSessionTiming(const std::string& log_tsv);

}  // namespace relief::protocols

#endif  // RELIEF_PROTOCOLS_FRAME_RECORD_H_
