// The renderer backends that --backend names: the one place where a name
// becomes a backend, for every command that renders (relief render, relief
// stimuli).
#ifndef RELIEF_APP_BACKEND_H_
#define RELIEF_APP_BACKEND_H_

#include <string>

#include "protocols/stimulus_render.h"

namespace relief::app {

/// The factory of backend `name`: "cpu" (relief::stimuli's renderer). "gl"
/// (relief::stimuli_gl) is not in this build: UsageError, as for any other
/// name.
protocols::BackendFactory BackendFor(const std::string& name);

}  // namespace relief::app

#endif  // RELIEF_APP_BACKEND_H_
