#include "app/backend.h"

#include "app/command.h"

namespace relief::app {

protocols::BackendFactory BackendFor(const std::string& name) {
  if (name == "cpu") return protocols::MakeCpuBackend;
  if (name == "gl") {
    // The GL backend (relief::stimuli_gl) plugs in here: a factory that
    // makes one offscreen renderer per calling thread.
    throw UsageError(
        "--backend gl is not available in this build; use --backend cpu");
  }
  throw UsageError("--backend '" + name + "' is not cpu or gl");
}

}  // namespace relief::app
