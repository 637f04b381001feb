// The protocol schema's validator: one pass over a parsed TOML document that
// fills a Protocol and records a Diagnostic for every problem (file, line,
// dotted key, message). protocols/README.md is the schema it checks.
//
// The reading is split by TOML section, one member function per table and
// one source file per group of sections:
//   schema_parser.cc     the document, [experiment], [design],
//                        [presentation], [breaks] and the cross-section
//                        totals (guess rate, planned trials)
//   schema_intervals.cc  [test], [reference], [paired]
//   schema_staircase.cc  [staircase], [staircase.updown], [staircase.quest]
//   schema_factors.cc    [factors] and the texture and mesh assets
//   schema_display.cc    [display] (with its calibration table), [stimulus]
//   schema_session.cc    [timing], [response], [practice], [instructions]
// Sections are read in the order of Run(); later ones depend on what earlier
// ones set (the design type, the modes, the layout, the display geometry).
#ifndef RELIEF_PROTOCOLS_INTERNAL_SCHEMA_PARSER_H_
#define RELIEF_PROTOCOLS_INTERNAL_SCHEMA_PARSER_H_

#include <toml++/toml.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "relief/protocols/protocol.h"
#include "relief/stimuli/shading.h"
#include "schema_reader.h"

namespace relief::protocols::internal {

/// The largest seed a protocol may give.
inline constexpr int64_t kMaxSeed = INT64_MAX;
/// The most trials a protocol may plan (practice included).
inline constexpr size_t kMaxTrials = 100000;

/// 's' in single quotes.
std::string Quote(const std::string& s);
/// Each item quoted, separated by ", ".
std::string JoinQuoted(const std::vector<std::string>& items);

class SchemaParser {
 public:
  SchemaParser(DiagnosticSink* sink, Protocol* protocol,
               const LoadOptions& options)
      : sink_(sink), p_(protocol), options_(options) {}

  /// Reads every section of `root_table` into the protocol.
  void Run(const toml::table& root_table);

 private:
  TableReader Required(TableReader& root, const std::string& key);

  // schema_parser.cc
  void ReadExperiment(TableReader& t);
  void ReadDesign(TableReader& t);
  void ReadPresentation(TableReader& t);
  void ReadBreaks(TableReader& t);
  void CheckTotals(TableReader& design);
  void ResolveGuessRate(TableReader& design);
  void CheckPlannedTrials(TableReader& design);

  // schema_intervals.cc
  std::optional<stimuli::Mode> ReadMode(TableReader& t, const std::string& key,
                                        bool allow_physical);
  void ReadTest(TableReader& t);
  void ReadReference(TableReader& t);
  void ReadPhysicalSurface(TableReader& t);
  void ReadPaired(TableReader& t);
  bool UsesFactorS() const;
  bool UsesPhysical() const;

  // schema_staircase.cc
  void ReadStaircase(TableReader& t);
  void ReadUpDown(TableReader& t);
  void ReadQuest(TableReader& t);

  // schema_factors.cc
  void CheckAsset(TableReader& t, const std::string& element_key, int line,
                  const std::string& name, bool is_mesh);
  void CheckAssets(TableReader& t, const std::string& key,
                   const std::vector<std::string>& names, bool is_mesh);
  void ReadFactors(TableReader& t);

  // schema_display.cc
  void ReadDisplay(TableReader& t);
  void ReadCalibration(TableReader& t);
  std::optional<std::pair<int, int>> ReadPixelSize(TableReader& t,
                                                   const std::string& key,
                                                   int lo, int hi);
  std::optional<std::pair<double, double>> ReadDegreeSize(
      TableReader& t, const std::string& key, const Range& range);
  bool HasVisualAngleGeometry() const;
  void ReadStimulus(TableReader& t);
  void ReadStimulusSize(TableReader& t);
  void ReadStimulusGap(TableReader& t);
  void CheckStimulusFitsScreen(TableReader& t);
  void ReadStimulusShading(TableReader& t);

  // schema_session.cc
  std::optional<Duration> ReadDuration(TableReader& t, const std::string& name,
                                       bool positive);
  void ReadTiming(TableReader& t);
  std::optional<std::string> ReadKeyName(TableReader& t, const std::string& key,
                                         const std::string& name, int line);
  void ReadResponse(TableReader& t);
  void ReadPractice(TableReader& t);
  void ReadInstructions(TableReader& t);

  DiagnosticSink* sink_;
  Protocol* p_;
  const LoadOptions& options_;
  std::optional<DesignType> type_;
  std::optional<double> guess_rate_;
  bool method_known_ = false;
};

}  // namespace relief::protocols::internal

#endif  // RELIEF_PROTOCOLS_INTERNAL_SCHEMA_PARSER_H_
