#include "relief/protocols/protocol.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "protocols/internal/random.h"
#include "protocols/internal/schema_reader.h"
#include "relief/base/file.h"
#include "relief/protocols/trial_list.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Mode;

using testing::ExamplesDir;
using testing::TempDir;
using testing::WriteFile;

// Line numbers matter: the cases below refer to them.
const char* const kBaseLines[] = {
    "schema = 1",                     // 1
    "[experiment]",                   // 2
    "task = \"t\"",                   // 3
    "seed = 1",                       // 4
    "[design]",                       // 5
    "type = \"constant\"",            // 6
    "repetitions = 2",                // 7
    "[factors]",                      // 8
    "s = [0.0, 0.1]",                 // 9
    "theta_deg = [30, 60]",           // 10
    "object = \"plane\"",             // 11
    "texture = \"builtin:plaster\"",  // 12
};
constexpr int kBaseCount = 12;

std::string Base(int replace_line = 0, const std::string& with = "",
                 const std::string& append = "") {
  std::string out;
  for (int i = 1; i <= kBaseCount; ++i) {
    if (i == replace_line) {
      if (!with.empty()) out += with + "\n";
    } else {
      out += std::string(kBaseLines[i - 1]) + "\n";
    }
  }
  return out + append;
}

std::string Replace(std::string text, const std::string& from,
                    const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

LoadResult Parse(const std::string& text, const std::string& dir = "/tmp") {
  return ParseProtocol(text, dir + "/p.toml");
}

struct Case {
  const char* name;
  std::string text;
  int line;
  const char* key;
  const char* message;  // a substring
};

std::string Dump(const LoadResult& r) {
  std::string out;
  for (const Diagnostic& d : r.diagnostics) out += d.ToString() + "\n";
  return out;
}

TEST(ProtocolTest, BaseIsValid) {
  const LoadResult r = Parse(Base());
  ASSERT_TRUE(r.ok()) << Dump(r);
  const Protocol& p = *r.protocol;
  EXPECT_EQ(p.experiment.task, "t");
  EXPECT_EQ(p.design, DesignType::kConstant);
  EXPECT_EQ(p.repetitions, 2);
  EXPECT_EQ(p.factors.s, (std::vector<double>{0.0, 0.1}));
  EXPECT_EQ(p.test_mode, Mode::k25D);
  EXPECT_EQ(p.reference_mode, Mode::kDiffuse);
  EXPECT_DOUBLE_EQ(p.guess_rate, 0.5);
  EXPECT_EQ(p.factors.phi_deg, (std::vector<double>{0}));
  EXPECT_EQ(p.response.keys, (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(p.sha256.size(), 64u);
}

// Long by design: a flat table of bad protocols, one entry per error.
TEST(ProtocolTest, EveryErrorNamesItsLineAndKey) {
  const std::vector<Case> cases = {
      {"float for integer", Base(7, "repetitions = 2.5"), 7,
       "design.repetitions", "expected an integer"},
      {"out of range", Base(7, "repetitions = 0"), 7, "design.repetitions",
       "[1, 10000]"},
      {"string for integer", Base(7, "repetitions = \"2\""), 7,
       "design.repetitions", "got a string"},
      {"misspelt key", Base(7, "repetitons = 2"), 7, "design.repetitons",
       "did you mean 'repetitions'"},
      {"missing key", Base(7, ""), 5, "design.repetitions", "missing"},
      {"s above 1", Base(9, "s = [0.0, 1.5]"), 9, "factors.s[1]",
       "must be in [0, 1], got 1.5"},
      {"s repeated", Base(9, "s = [0.1, 0.1]"), 9, "factors.s[1]", "repeats"},
      {"element line", Base(9, "s = [\n0.0,\n2.0]"), 11, "factors.s[1]",
       "must be in [0, 1]"},
      {"theta above 90", Base(10, "theta_deg = [30, 95]"), 10,
       "factors.theta_deg[1]", "[0, 90]"},
      {"theta nan", Base(10, "theta_deg = nan"), 10, "factors.theta_deg",
       "nan"},
      {"theta inf", Base(10, "theta_deg = [inf]"), 10, "factors.theta_deg[0]",
       "inf"},
      {"unknown object", Base(11, "object = \"cube\""), 11, "factors.object",
       "unknown object 'cube'"},
      {"missing mesh", Base(11, "object = \"missing.obj\""), 11,
       "factors.object", "mesh file not found"},
      {"unknown builtin", Base(12, "texture = \"builtin:wood\""), 12,
       "factors.texture", "unknown built-in texture"},
      {"missing texture",
       Base(12, "texture = [\"builtin:plaster\", \"no.png\"]"), 12,
       "factors.texture[1]", "texture file not found"},
      {"bad design", Base(6, "type = \"yesno\""), 6, "design.type",
       "'constant', 'paired' or 'staircase'"},
      {"syntax", Base(7, "repetitions = "), 7, "toml", "syntax error"},
      {"schema version", Base(1, "schema = 2"), 1, "schema",
       "unsupported schema version 2"},
      {"negative duration", Base(0, "", "[timing]\nstimulus_ms = -5\n"), 14,
       "timing.stimulus_ms", "(0, 600000]"},
      {"both units",
       Base(0, "", "[timing]\nfixation_ms = 100\nfixation_frames = 3\n"), 15,
       "timing.fixation_frames", "not both"},
      {"same keys", Base(0, "", "[response]\nkeys = [\"f\", \"f\"]\n"), 14,
       "response.keys[1]", "repeats"},
      {"bad key name", Base(0, "", "[response]\nkeys = [\"f\", \"F\"]\n"), 14,
       "response.keys[1]", "unknown key name 'F'"},
      {"pause key answers",
       Base(0, "", "[response]\nkeys = [\"f\", \"j\"]\npause_key = \"j\"\n"),
       15, "response.pause_key", "also a response key"},
      {"gamma and table",
       Base(0, "",
            "[display]\ngamma = 2.2\ncalibration = [[0, 1], [255, 100]]\n"),
       15, "display.calibration", "not both"},
      {"table not increasing",
       Base(0, "",
            "[display]\ncalibration = [\n [0, 1],\n [128, 0.5],\n [255, "
            "100]]\n"),
       16, "display.calibration[1]", "increase strictly"},
      {"table ends early",
       Base(0, "", "[display]\ncalibration = [[0, 1], [200, 100]]\n"), 14,
       "display.calibration", "end at 255"},
      {"degrees without geometry", Base(0, "", "[stimulus]\nsize_deg = 5\n"),
       14, "stimulus.size_deg", "viewing_distance_cm"},
      {"does not fit",
       Base(0, "",
            "[stimulus]\nsize_px = 600\n[display]\nscreen_width_px = 1000\n"),
       14, "stimulus.size_px", "1264 pixels across"},
      {"foreign table", Base(0, "", "[staircase]\nmethod = \"updown\"\n"), 13,
       "staircase", "only used by staircase designs"},
      {"unknown table", Base(0, "", "[experimnet]\nx = 1\n"), 13, "experimnet",
       "did you mean 'experiment'"},
      {"missing seed", Base(4, ""), 2, "experiment.seed", "missing"},
      {"bad task label", Base(3, "task = \"my task\""), 3, "experiment.task",
       "letters or digits"},
      {"physical on a cylinder",
       Base(11, "object = \"cylinder\"", "[reference]\nmode = \"physical\"\n"),
       11, "factors.object", "planes only"},
      {"physical test", Base(0, "", "[test]\nmode = \"physical\"\n"), 14,
       "test.mode", "only for references"},
      {"reference s without 2.5d",
       Base(0, "", "[reference]\nmode = \"diffuse\"\ns = 0.1\n"), 15,
       "reference.s", "only used when reference.mode is '2.5d'"},
      {"blocks do not divide",
       Replace(Base(), "repetitions = 2", "repetitions = 2\nblocks = 3"), 8,
       "design.blocks", "multiple of design.blocks"},
      {"dither bits", Base(0, "", "[display]\ndither_bits = 4\n"), 14,
       "display.dither_bits", "0 (off) or 9 to 16"},
      {"fiducial word", Base(0, "", "[stimulus]\nfiducial = \"medain\"\n"), 14,
       "stimulus.fiducial", "'median', 'mean'"},
      {"fiducial value", Base(0, "", "[stimulus]\nfiducial = 0\n"), 14,
       "stimulus.fiducial", "(0, 1]"},
      {"practice count", Base(0, "", "[practice]\ntrials = -1\n"), 14,
       "practice.trials", "[0, 1000]"},
      {"array of tables", Base(0, "", "[[breaks]]\nevery_trials = 2\n"), 13,
       "breaks", "expected a table"},
      {"sequential needs duration",
       Base(0, "",
            "[presentation]\nlayout = \"sequential\"\n[timing]\niti_ms = 1\n"),
       15, "timing.stimulus_ms", "sequential presentation needs"},
      {"isi side by side", Base(0, "", "[timing]\nisi_ms = 100\n"), 14,
       "timing.isi_ms", "only used by sequential"},
      {"too many trials",
       Replace(Base(7, "repetitions = 10000"), "theta_deg = [30, 60]",
               "theta_deg = [10, 20, 30, 40, 50, 60, 70]"),
       7, "design.repetitions", "at most 100000"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const LoadResult r = Parse(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    bool found = false;
    for (const Diagnostic& d : r.diagnostics) {
      if (d.line == c.line && d.key == c.key &&
          d.message.find(c.message) != std::string::npos) {
        found = true;
      }
      EXPECT_GE(d.line, 1);
      EXPECT_FALSE(d.key.empty());
    }
    EXPECT_TRUE(found) << "wanted line " << c.line << " key " << c.key
                       << " message ~ " << c.message << "\ngot:\n"
                       << Dump(r);
  }
}

TEST(ProtocolTest, DiagnosticFormat) {
  const LoadResult r = ParseProtocol(Base(7, "repetitions = 0"), "dir/p.toml");
  ASSERT_EQ(r.diagnostics.size(), 1u) << Dump(r);
  EXPECT_EQ(r.diagnostics[0].ToString(),
            "dir/p.toml:7: design.repetitions: must be an integer in [1, "
            "10000], got 0");
}

TEST(ProtocolTest, ReportsEveryProblemInLineOrder) {
  const LoadResult r =
      Parse(Base(9, "s = [2.0]", "[timing]\niti_ms = -1\nbogus = 1\n"));
  ASSERT_EQ(r.diagnostics.size(), 3u) << Dump(r);
  EXPECT_EQ(r.diagnostics[0].line, 9);
  EXPECT_EQ(r.diagnostics[1].line, 14);
  EXPECT_EQ(r.diagnostics[2].line, 15);
  EXPECT_EQ(r.diagnostics[2].key, "timing.bogus");
}

TEST(ProtocolTest, UnreadableFileHasNoLine) {
  const LoadResult r = LoadProtocol("/nonexistent/p.toml");
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.diagnostics[0].line, 0);
  EXPECT_NE(r.diagnostics[0].ToString().find("/nonexistent/p.toml: file: "),
            std::string::npos);
}

TEST(ProtocolTest, RelativeAssetsResolveAgainstTheProtocolFolder) {
  TempDir dir;
  WriteFile(dir / "textures/bark.png", "not really a png");
  WriteFile(dir / "meshes/bunny.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string text = Replace(
      Base(11, "object = [\"plane\", \"meshes/bunny.obj\"]"),
      "texture = \"builtin:plaster\"", "texture = \"textures/bark.png\"");
  WriteFile(dir / "p.toml", text);
  std::vector<std::pair<std::string, bool>> checked;
  LoadOptions options;
  options.check_asset = [&checked](const std::string& path, bool is_mesh) {
    checked.emplace_back(path, is_mesh);
    return std::string();
  };
  const LoadResult r = LoadProtocol(dir / "p.toml", options);
  ASSERT_TRUE(r.ok()) << Dump(r);
  ASSERT_EQ(checked.size(), 2u);
  EXPECT_EQ(checked[0].first, dir / "meshes/bunny.obj");
  EXPECT_TRUE(checked[0].second);
  EXPECT_EQ(checked[1].first, dir / "textures/bark.png");
  EXPECT_FALSE(checked[1].second);

  // The hook's verdict becomes a diagnostic on the asset's line.
  options.check_asset = [](const std::string&, bool is_mesh) {
    return std::string(is_mesh ? "" : "not an image");
  };
  const LoadResult rejected = LoadProtocol(dir / "p.toml", options);
  ASSERT_EQ(rejected.diagnostics.size(), 1u) << Dump(rejected);
  EXPECT_EQ(rejected.diagnostics[0].line, 12);
  EXPECT_EQ(rejected.diagnostics[0].message, "not an image");

  // Meshes are read by the loader itself, within the mesh reader's limits:
  // a material file that would block or never end is refused on its line.
  WriteFile(dir / "meshes/bunny.obj",
            "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const LoadResult hostile = LoadProtocol(dir / "p.toml");
  ASSERT_EQ(hostile.diagnostics.size(), 1u) << Dump(hostile);
  EXPECT_EQ(hostile.diagnostics[0].line, 11);
  EXPECT_EQ(hostile.diagnostics[0].message,
            dir / "meshes/bunny.obj" +
                ":1: mtllib: material file /dev/zero: not a regular file (a "
                "FIFO, device or socket)");
}

TEST(ProtocolTest, SizesInDegreesOfVisualAngle) {
  const LoadResult r = Parse(Base(
      0, "",
      "[stimulus]\nsize_deg = 10\ngap_deg = 1\n[display]\nviewing_distance_cm "
      "= 57\nscreen_width_cm = 50\nscreen_width_px = 2000\n"));
  ASSERT_TRUE(r.ok()) << Dump(r);
  // 2 * 57 * tan(5 deg) = 9.9738 cm at 40 px/cm.
  EXPECT_EQ(r.protocol->stimulus.width_px, 399);
  EXPECT_EQ(r.protocol->stimulus.height_px, 399);
  EXPECT_EQ(r.protocol->stimulus.size_source, SizeSource::kDegrees);
  EXPECT_EQ(r.protocol->stimulus.gap_px, 40);
  EXPECT_EQ(PixelsForDegrees(10, 57, 50, 2000), 399);
}

TEST(ProtocolTest, DefaultsFollowTheDesign) {
  const std::string staircase = R"(schema = 1
[experiment]
task = "x"
seed = 3
[design]
type = "staircase"
[staircase]
method = "quest"
start = 0.1
max_trials = 20
[factors]
theta_deg = 40
object = "plane"
texture = "builtin:gaussian"
[reference]
mode = "physical"
)";
  const LoadResult r = Parse(staircase);
  ASSERT_TRUE(r.ok()) << Dump(r);
  EXPECT_DOUBLE_EQ(r.protocol->guess_rate, 0.0);  // a matching design
  EXPECT_EQ(r.protocol->practice.s, (std::vector<double>{0.1}));
  EXPECT_EQ(r.protocol->reference_preset, "low");

  const std::string sequential =
      Base(0, "",
           "[presentation]\nlayout = \"sequential\"\n[timing]\n"
           "stimulus_frames = 20\n");
  const LoadResult s = Parse(sequential);
  ASSERT_TRUE(s.ok()) << Dump(s);
  EXPECT_EQ(s.protocol->response.keys, (std::vector<std::string>{"1", "2"}));
  EXPECT_EQ(s.protocol->timing.stimulus->Frames(60), 20);
  EXPECT_EQ(s.protocol->timing.fixation.Frames(60), 30);  // 500 ms
  EXPECT_EQ(s.protocol->timing.fixation.Frames(144), 72);
}

TEST(ProtocolTest, EveryExampleProtocolPassesCheck) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ExamplesDir())) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    const LoadResult r = LoadProtocol(entry.path().string());
    EXPECT_TRUE(r.ok()) << Dump(r);
    ++count;
  }
  EXPECT_GE(count, 3);
}

// Mutates the examples in many ways: the parser never crashes, and every
// problem it reports has a line and a key.
// Found by tests/fuzz/protocol_fuzzer: TOML's syntax errors quote the
// offending characters, a newline included, and quoted keys may hold
// control characters; every diagnostic is still one line.
TEST(ProtocolTest, DiagnosticsAreOneLineWhateverTheFileHolds) {
  for (const std::string& text :
       {std::string("schema = i\n[experimentiti_ms]\ntask = \"x\"\n\n"),
        Base(0, "", "\"a\\nb\\u0001\" = 1\n"),
        std::string("schema = 1\n[\"x\\ty\"]\n")}) {
    const LoadResult r = ParseProtocol(text, "p.toml");
    ASSERT_FALSE(r.ok()) << text;
    for (const Diagnostic& d : r.diagnostics) {
      EXPECT_EQ(d.ToString().find_first_of("\n\r\t"), std::string::npos)
          << d.ToString();
    }
  }
  const LoadResult r = ParseProtocol(Base(0, "", "\"a\\nb\" = 1\n"), "p.toml");
  ASSERT_FALSE(r.diagnostics.empty());
  EXPECT_NE(r.diagnostics[0].ToString().find("a\\nb"), std::string::npos)
      << r.diagnostics[0].ToString();
}

TEST(ProtocolTest, MutatedProtocolsNeverCrashAndAlwaysNameALine) {
  const std::vector<std::string> tokens = {"-1",
                                           "0",
                                           "1e300",
                                           "nan",
                                           "-inf",
                                           "\"\"",
                                           "\"x\"",
                                           "true",
                                           "[]",
                                           "[[]]",
                                           "{}",
                                           "1.5",
                                           "99999999999999999999",
                                           "[1, \"a\"]",
                                           "\"builtin:nope\"",
                                           "\"../../etc/passwd\"",
                                           "1979-05-27",
                                           "= ="};
  internal::Rng rng(12345);
  int mutations = 0, rejected = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ExamplesDir())) {
    if (entry.path().extension() != ".toml") continue;
    const std::string original = testing::ReadFile(entry.path().string());
    std::vector<std::string> lines;
    {
      size_t start = 0;
      while (start < original.size()) {
        const size_t end = original.find('\n', start);
        lines.push_back(original.substr(start, end - start));
        if (end == std::string::npos) break;
        start = end + 1;
      }
    }
    for (int m = 0; m < 300; ++m) {
      std::vector<std::string> mutated = lines;
      const size_t i = rng.Below(mutated.size());
      std::string text;
      switch (rng.Below(6)) {
        case 0:  // delete a line
          mutated.erase(mutated.begin() + static_cast<long>(i));
          break;
        case 1:  // duplicate a line
          mutated.insert(mutated.begin() + static_cast<long>(i), mutated[i]);
          break;
        case 2: {  // replace a value
          const size_t eq = mutated[i].find('=');
          if (eq != std::string::npos) {
            mutated[i] = mutated[i].substr(0, eq + 1) + " " +
                         tokens[rng.Below(tokens.size())];
          }
          break;
        }
        case 3:  // swap two lines
          std::swap(mutated[i], mutated[rng.Below(mutated.size())]);
          break;
        case 4:  // insert garbage bytes
          mutated[i].insert(
              rng.Below(mutated[i].size() + 1),
              std::string(1 + rng.Below(3), static_cast<char>(rng.Below(256))));
          break;
        case 5:  // rename a key
          if (mutated[i].find('=') != std::string::npos) {
            mutated[i].insert(0, "x");
          }
          break;
      }
      for (const std::string& line : mutated) text += line + "\n";
      if (rng.Below(8) == 0) text.resize(rng.Below(text.size() + 1));
      const LoadResult r = ParseProtocol(text, entry.path().string());
      ++mutations;
      if (!r.ok()) {
        ++rejected;
        ASSERT_FALSE(r.diagnostics.empty());
        for (const Diagnostic& d : r.diagnostics) {
          EXPECT_GE(d.line, 1) << d.ToString();
          EXPECT_FALSE(d.key.empty()) << d.ToString();
          EXPECT_FALSE(d.message.empty()) << d.ToString();
        }
      } else {
        // A protocol that passes must yield a usable trial list.
        const TrialList list = GenerateTrialList(*r.protocol, 1);
        const TrialListParse back =
            ParseTrialList(FormatTrialList(list, *r.protocol), *r.protocol, 1);
        ASSERT_TRUE(back.list.has_value()) << back.error;
        EXPECT_EQ(back.list->trials, list.trials);
      }
    }
  }
  EXPECT_GT(mutations, 900);
  EXPECT_GT(rejected, mutations / 3);
}

namespace depth {

std::string Repeat(const std::string& part, int n, const std::string& sep) {
  std::string out;
  for (int i = 0; i < n; ++i) out += (i ? sep : "") + part;
  return out;
}

using internal::FindExcessiveDepth;
using internal::kMaxTomlDepth;

TEST(TomlDepthTest, CountsKeysHeadersArraysAndInlineTablesTogether) {
  EXPECT_FALSE(FindExcessiveDepth("a.b.c = 1.5\n[x.y]\nz = [[1], [2]]\n"));
  // A dotted key of n parts has n - 1 dots.
  EXPECT_FALSE(FindExcessiveDepth(Repeat("a", 65, ".") + " = 1", 64));
  const auto key =
      FindExcessiveDepth("x = 1\n" + Repeat("a", 66, ".") + " = 1");
  ASSERT_TRUE(key);
  EXPECT_EQ(key->line, 2);
  EXPECT_EQ(key->depth, 65);
  // A header's bracket is one level.
  EXPECT_FALSE(FindExcessiveDepth("[" + Repeat("a", 64, ".") + "]"));
  EXPECT_TRUE(FindExcessiveDepth("[" + Repeat("a", 65, ".") + "]"));
  EXPECT_FALSE(
      FindExcessiveDepth("x = " + std::string(64, '[') + std::string(64, ']')));
  EXPECT_TRUE(
      FindExcessiveDepth("x = " + std::string(65, '[') + std::string(65, ']')));
  // Levels add up along a path: keys of inline tables inside arrays.
  // 9 inline tables, each under a key of 8 parts (7 dots): 9 * 8 levels.
  const std::string nested =
      "x = " + Repeat("{" + Repeat("a", 8, ".") + " = ", 9, "") + "1" +
      std::string(9, '}');
  EXPECT_TRUE(FindExcessiveDepth(nested));
  EXPECT_FALSE(FindExcessiveDepth(nested, 9 * 8));
  // Siblings do not add up: each pair starts again at its table's level.
  EXPECT_FALSE(FindExcessiveDepth(Repeat("a.b.c = 1", 1000, "\n")));
  EXPECT_FALSE(FindExcessiveDepth("x = [" + Repeat("[1.5]", 1000, ", ") + "]"));
}

TEST(TomlDepthTest, StringsAndCommentsAreNotStructure) {
  const std::string dots(500, '.');
  const std::string brackets(500, '[');
  for (const std::string& text :
       {"s = \"" + dots + brackets + "\"", "s = '" + dots + brackets + "'",
        "s = \"\"\"\n" + dots + "\n" + brackets + "\"\"\"",
        "s = '''" + dots + "'''", "s = \"\\\"" + dots + "\"",
        "# " + dots + brackets, "\"" + dots + "\" = 1",
        "s = \"\"\"" + dots + "\"\"\"\"\"", "s = '''x''''' # " + brackets}) {
    EXPECT_FALSE(FindExcessiveDepth(text)) << text.substr(0, 40);
  }
  // What follows a string is counted again, with the right line.
  const auto after =
      FindExcessiveDepth("s = \"\"\"\n\n\"\"\"\n" + std::string(70, '['));
  ASSERT_TRUE(after);
  EXPECT_EQ(after->line, 4);
  // An unterminated string ends at its line.
  EXPECT_TRUE(
      FindExcessiveDepth("s = \"abc\n" + Repeat("a", 80, ".") + " = 1"));
}

TEST(TomlDepthTest, DeepProtocolsAreRefusedWithALineNotACrash) {
  // Each of these overflowed the parser's stack (a signal) before the limit.
  for (const std::string& text :
       {Repeat("a", 32000, ".") + " = 1\n",
        "[" + Repeat("a", 50000, ".") + "]\n",
        Base() + "[x]\ny = " + std::string(200000, '[') + "\n"}) {
    const LoadResult r = ParseProtocol(text, "deep.toml");
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].key, "toml");
    EXPECT_NE(r.diagnostics[0].message.find("nests deeper than 64 levels"),
              std::string::npos)
        << r.diagnostics[0].ToString();
  }
  // The deepest text that passes the scan reaches the parser and its
  // answer is an ordinary diagnostic.
  for (const std::string& text :
       {Repeat("a", kMaxTomlDepth + 1, ".") + " = 1\n",
        "[" + Repeat("a", kMaxTomlDepth, ".") + "]\n",
        "x = " + std::string(kMaxTomlDepth, '[') +
            std::string(kMaxTomlDepth, ']') + "\n"}) {
    const LoadResult r = ParseProtocol(text, "deep.toml");
    EXPECT_FALSE(r.ok());
    for (const Diagnostic& d : r.diagnostics) {
      EXPECT_EQ(d.message.find("nests deeper"), std::string::npos)
          << d.ToString();
    }
  }
}

TEST(TomlDepthTest, ThousandsOfProblemsAreCountedNotListed) {
  std::string text = Base();
  for (int i = 0; i < 5000; ++i) text += "[x" + std::to_string(i) + "]\n";
  const LoadResult r = ParseProtocol(text, "many.toml");
  ASSERT_EQ(r.diagnostics.size(), 1001u);
  EXPECT_EQ(r.diagnostics.back().ToString(),
            "many.toml: file: and 4000 more problems (the first 1000 are "
            "listed)");
}

TEST(TomlDepthTest, LoadProtocolReadsOnlyBoundedRegularFiles) {
  TempDir dir;
  const std::string fifo = dir / "fifo.toml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  const std::string big = dir / "big.toml";
  WriteFile(big, std::string(kMaxProtocolBytes + 1, '#'));
  for (const auto& [path, why] :
       std::vector<std::pair<std::string, std::string>>{
           {fifo, "not a regular file"},
           {"/dev/zero", "not a regular file"},
           {dir.path(), "is a folder"},
           {big, "larger than the limit of"},
           {dir / "none.toml", "no such file"}}) {
    const LoadResult r = LoadProtocol(path);
    ASSERT_EQ(r.diagnostics.size(), 1u) << path;
    EXPECT_EQ(r.diagnostics[0].ToString().rfind(
                  path + ": file: cannot read: " + why, 0),
              0u)
        << r.diagnostics[0].ToString();
  }
}

}  // namespace depth
}  // namespace
}  // namespace relief::protocols
