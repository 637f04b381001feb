// libFuzzer target: the protocol parser (protocols::ParseProtocol) on any
// text. A protocol that parses must give a trial list that survives its
// own text form (FormatTrialList, then ParseTrialList); every diagnostic
// must name a line within the text.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "relief/protocols/protocol.h"
#include "relief/protocols/trial_list.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace relief::protocols;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  LoadOptions options;
  options.require_assets = false;  // no file system behind the fuzzer
  const LoadResult r = ParseProtocol(text, "fuzz.toml", options);
  if (!r.ok()) {
    if (r.diagnostics.empty()) relief::fuzz::Fail("rejected without a reason");
    int lines = 1;
    for (char c : text) lines += c == '\n';
    for (const Diagnostic& d : r.diagnostics) {
      if (d.line < 0 || d.line > lines) {
        relief::fuzz::Fail("diagnostic names line " + std::to_string(d.line) +
                           " of " + std::to_string(lines) + ": " +
                           d.ToString());
      }
      if (d.ToString().find('\n') != std::string::npos) {
        relief::fuzz::Fail("diagnostic is not one line: " + d.ToString());
      }
    }
    return 0;
  }
  const Protocol& p = *r.protocol;
  const uint64_t seed = SessionSeed(p.experiment.seed, "fuzz", 1);
  const TrialList list = GenerateTrialList(p, seed);
  const std::string saved = FormatTrialList(list, p);
  const TrialListParse back = ParseTrialList(saved, p, seed);
  if (!back.list) {
    relief::fuzz::Fail("a generated trial list does not read back: " +
                       back.error);
  }
  return 0;
}
