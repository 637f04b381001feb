// The renderer backends that --backend names: the one place where a name
// becomes a backend, for every command that renders (relief render, relief
// stimuli).
#ifndef RELIEF_APP_BACKEND_H_
#define RELIEF_APP_BACKEND_H_

#include <string>

#include "relief/protocols/stimulus_render.h"

namespace relief::app {

/// The factory of backend `name`: "cpu" (relief::stimuli's renderer) or "gl"
/// (relief::stimuli_gl, offscreen; a context is made on first use, and its
/// absence is an error of Render). Any other name: UsageError.
protocols::BackendFactory BackendFor(const std::string& name);

/// True when every backend of `name` must be used by one thread (GL
/// contexts are current on one thread at a time): render serially.
bool BackendIsSerial(const std::string& name);

}  // namespace relief::app

#endif  // RELIEF_APP_BACKEND_H_
