// libFuzzer target: the trial-log and trial-list readers of the session
// engine (protocols::ParseLog, protocols::ParseTrialList against the
// example protocol roughness-2afc.toml), on any text.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "relief/protocols/data_log.h"
#include "relief/protocols/protocol.h"
#include "relief/protocols/trial_list.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

const relief::protocols::Protocol& Example() {
  static const relief::protocols::Protocol protocol = [] {
    relief::protocols::LoadOptions o;
    o.require_assets = false;
    auto r = relief::protocols::LoadProtocol(
        RELIEF_SOURCE_DIR "/protocols/roughness-2afc.toml", o);
    if (!r.ok()) relief::fuzz::Fail("the example protocol does not load");
    return *r.protocol;
  }();
  return protocol;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace relief::protocols;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const LogRead log = ParseLog(text);
  if (log.table) {
    for (const auto& row : log.table->rows) {
      if (row.size() != log.table->header.size()) {
        relief::fuzz::Fail("a row of another width than the header");
      }
    }
  } else if (log.error.empty()) {
    relief::fuzz::Fail("log rejected without a reason");
  }
  const TrialListParse list = ParseTrialList(text, Example(), 7);
  if (!list.list && list.error.empty()) {
    relief::fuzz::Fail("trial list rejected without a reason");
  }
  return 0;
}
