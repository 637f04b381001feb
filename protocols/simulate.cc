#include "relief/protocols/simulate.h"

#include <algorithm>

namespace relief::protocols {

bool SimulateOptions::IsValid(std::string* why) const {
  if (observer_index < 1) {
    if (why) *why = "observer index must be >= 1";
    return false;
  }
  return session.IsValid(why);
}

SimulateSummary SimulateSession(const Protocol& protocol,
                                const ObserverModel& model,
                                const SimulateOptions& options) {
  SimulateSummary summary;
  std::string why;
  if (!options.IsValid(&why)) {
    summary.error = why;
    summary.input_error = true;
    return summary;
  }
  ObserverMake made =
      MakeObserver(model, protocol, options.observer_index, options.measure);
  if (!made.observer) {
    summary.error = "--model: " + made.error;
    summary.input_error = true;
    return summary;
  }
  SessionOptions session_options = options.session;
  session_options.observer_model = model.text;
  // Responses are a function of the seed and the trial: a resume
  // regenerates whatever a crash lost, so the log is synced per block.
  session_options.log_sync = SessionOptions::LogSync::kEveryBlock;
  SessionOpen open = Session::Open(protocol, session_options);
  if (!open.session) {
    summary.error = open.error;
    summary.input_error = open.code == StatusCode::kInvalidInput;
    summary.already_complete = open.already_complete;
    summary.session = open.session_number;
    return summary;
  }
  Session& session = *open.session;
  summary.paths = session.paths();
  summary.session = session.session_number();
  summary.run = session.run();

  double clock = 0;  // seconds since the run's start
  while (true) {
    const Event event = session.Next();
    if (event.kind == EventKind::kFinished) {
      if (!event.error.empty()) {
        summary.error = event.error;
        return summary;
      }
      summary.completed = true;
      break;
    }
    if (event.kind != EventKind::kTrial) continue;
    if (options.stop_after >= 0 &&
        summary.trials_this_run >= options.stop_after) {
      summary.error = session.Quit();
      summary.trials_total = session.trials_done();
      return summary;
    }
    const Trial& trial = *event.trial;
    const TrialTiming& timing = trial.timing;
    const double frame = 1.0 / timing.refresh_hz;
    auto wait = [&](int frames) {
      return SimulatedWaitFrames(model, frames) * frame;
    };
    const double fixation = wait(timing.fixation_frames);
    const double stimulus = wait(timing.stimulus_frames);
    const double onset = clock + fixation;
    const double last_onset = trial.layout == Layout::kSequential
                                  ? onset + stimulus + wait(timing.isi_frames)
                                  : onset;
    const SimulatedResponseTiming answer = SimulatedResponse(model, timing);
    const double rt = answer.response_time_s;
    const double timeout = answer.timeout_s;
    const SimulatedDecision decision = made.observer->Decide(trial);
    Response response;
    response.onset_s = onset;
    response.dropped_frames = 0;
    response.test_contrast = decision.test_contrast;
    response.reference_contrast = decision.reference_contrast;
    double end = 0;
    if (answer.times_out) {
      end = last_onset + std::max(timeout, stimulus);
    } else {
      const int chosen =
          decision.chose_test ? trial.test_interval : 1 - trial.test_interval;
      response.key = trial.keys[static_cast<size_t>(chosen)];
      response.response_time_s = rt;
      end = last_onset + std::max(rt, stimulus);
    }
    const std::string error = session.Record(response);
    if (!error.empty()) {
      summary.error = error;
      return summary;
    }
    ++summary.trials_this_run;
    clock = end + wait(timing.iti_frames);
  }
  summary.trials_total = session.trials_done();
  return summary;
}

}  // namespace relief::protocols
