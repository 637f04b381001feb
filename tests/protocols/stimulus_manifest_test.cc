#include "relief/protocols/stimulus_manifest.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "relief/protocols/stimulus_generate.h"
#include "relief/stimuli/image_io.h"
#include "tests/protocols/test_util.h"

namespace relief::protocols {
namespace {

using stimuli::Mode;

namespace fs = std::filesystem;
using testing::ReadFile;
using testing::TempDir;
using testing::WriteFile;

Protocol Load(const std::string& text,
              const std::string& path = "/tmp/p.toml") {
  LoadResult r = ParseProtocol(text, path);
  for (const Diagnostic& d : r.diagnostics) ADD_FAILURE() << d.ToString();
  return r.ok() ? *r.protocol : Protocol{};
}

// The small constant protocol at 24 x 16 pixels on a plane.
Protocol Small(const std::string& s_levels = "[0.0, 0.05, 0.1]") {
  std::string text = testing::SmallConstantProtocol();
  text.replace(text.find("[0.0, 0.05, 0.1]"), 16, s_levels);
  text += "[stimulus]\nsize_px = [24, 16]\n";
  return Load(text);
}

std::vector<StimulusItem> Items(const Protocol& p) {
  Result<std::vector<StimulusItem>> items = ProtocolStimuli(p, {});
  EXPECT_TRUE(items.ok()) << items.status().message();
  return items.ok() ? std::move(items).value() : std::vector<StimulusItem>{};
}

GenerateOptions Options(const std::string& out, Shard shard = {}) {
  GenerateOptions o;
  o.out_dir = out;
  o.jobs = 2;
  o.shard = shard;
  o.generator = {{"source", "test"}};
  o.software_version = "test";
  return o;
}

GenerateSummary Generate(const std::vector<StimulusItem>& items,
                         const GenerateOptions& o) {
  GenerateSummary s = GenerateStimuli(items, o);
  EXPECT_EQ(s.error, "");
  return s;
}

TEST(StimulusManifestTest, FileNamesAreReadableAndUnique) {
  StimulusItem item;
  item.spec.mode = Mode::k25D;
  item.spec.s = 0.09;
  item.spec.theta_deg = 40;
  item.hash = "0123456789abcdef";
  EXPECT_EQ(StimulusFileName(item, "png"),
            "2.5d_s0.09_th40_0123456789abcdef.png");
  item.spec.mode = Mode::kDiffuse;
  item.spec.phi_deg = -90;
  EXPECT_EQ(StimulusFileName(item, "tif"),
            "diffuse_th40_ph-90_0123456789abcdef.tif");
  item.spec.mode = Mode::kWarp;
  EXPECT_EQ(StimulusFileName(item, "exr"), "warp_0123456789abcdef.exr");
}

TEST(StimulusManifestTest, RowsRoundTripWithNaForWhatAModeIgnores) {
  const std::vector<StimulusItem> items = Items(Small());
  stimuli::ImageStatistics st;
  st.pixels = 384;
  st.mean = 0.1;
  st.p50 = 0;  // contrast undefined
  const WrittenFile written{1234, std::string(64, 'a')};
  std::vector<ManifestRow> rows;
  for (size_t i = 0; i < items.size(); ++i) {
    rows.push_back(MakeManifestRow(static_cast<int>(i) + 1,
                                   StimulusFileName(items[i], "png"),
                                   "ffffffffffffffff", items[i], st, written));
    EXPECT_EQ(rows.back().size(), ManifestColumns().size());
  }
  const std::string text = FormatManifest(rows);
  const Result<std::vector<ManifestRow>> back = ParseManifest(text);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(*back, rows);
  EXPECT_EQ(ManifestColumns()[FirstStatisticsColumn()], "pixels");
  const ManifestRow& test = rows[0];  // 2.5d, s 0
  EXPECT_EQ(ManifestValue(test, "mode"), "2.5d");
  EXPECT_EQ(ManifestValue(test, "s"), "0");
  EXPECT_EQ(ManifestValue(test, "fiducial"), "median");
  EXPECT_EQ(ManifestValue(test, "roughness"), "n/a");
  EXPECT_EQ(ManifestValue(test, "surface_preset"), "n/a");
  EXPECT_EQ(ManifestValue(test, "contrast"), "n/a");
  EXPECT_EQ(ManifestValue(test, "mean"), "0.10000000000000001");  // %.17g
  EXPECT_EQ(ManifestValue(test, "width_px"), "24");
  EXPECT_EQ(ManifestValue(test, "file_bytes"), "1234");
  EXPECT_EQ(ManifestValue(test, "file_sha256"), std::string(64, 'a'));
  const ManifestRow& reference = rows[1];  // diffuse
  EXPECT_EQ(ManifestValue(reference, "s"), "n/a");
  EXPECT_EQ(ManifestValue(reference, "profile"), "n/a");
  EXPECT_EQ(ManifestValue(reference, "theta_deg"), "30");
  EXPECT_EQ(ManifestValue(reference, "conditions"), "1,2,3");
  EXPECT_EQ(ManifestValue(reference, "slots"), "n/a");
  // Redescribing keeps the statistics.
  const ManifestRow moved =
      RedescribeRow(test, 9, "x.png", "0000000000000000", items[2]);
  EXPECT_EQ(ManifestValue(moved, "index"), "9");
  EXPECT_EQ(ManifestValue(moved, "s"), "0.050000000000000003");
  EXPECT_EQ(ManifestValue(moved, "mean"), ManifestValue(test, "mean"));
  EXPECT_EQ(ManifestValue(moved, "file_sha256"), std::string(64, 'a'));
  // Other headers and widths are refused.
  EXPECT_FALSE(ParseManifest("file\tmode\n").ok());
  const Result<std::vector<ManifestRow>> narrow =
      ParseManifest(text + "1\t2\n");
  EXPECT_FALSE(narrow.ok());
  EXPECT_NE(
      narrow.status().message().find("line " + std::to_string(rows.size() + 2)),
      std::string::npos);
}

TEST(StimulusManifestTest, SidecarRoundTrips) {
  ManifestInfo info;
  info.generator = {{"source", "grid"}, {"grid", "s=0,0.1"}};
  info.fingerprint = "abc";
  info.shard = {2, 5};
  info.stimuli_total = 10;
  info.stimuli_in_shard = 3;
  info.rows = 2;
  info.complete = false;
  info.manifest_sha256 = "def";
  info.software_version = "1.2";
  const Result<ManifestInfo> back = ParseManifestInfo(FormatManifestInfo(info));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(FormatManifestInfo(*back), FormatManifestInfo(info));
  EXPECT_EQ(back->generator, info.generator);
  EXPECT_FALSE(ParseManifestInfo("{}").ok());
  EXPECT_FALSE(ParseManifestInfo("not json").ok());
  EXPECT_EQ(ManifestFileName({2, 5}), "manifest-shard-2-of-5.tsv");
  EXPECT_EQ(ManifestInfoFileName({2, 5}), "manifest-shard-2-of-5.json");
  EXPECT_EQ(ManifestFileName({}), "manifest.tsv");
}

TEST(StimulusGenerateTest, ASecondRunRendersNothingAndAChangedLevelOnlyItself) {
  TempDir dir;
  const std::string out = dir / "out";
  const std::vector<StimulusItem> items = Items(Small());
  const GenerateSummary first = Generate(items, Options(out));
  EXPECT_EQ(first.total, 8);
  EXPECT_EQ(first.rendered, 8);
  EXPECT_EQ(first.up_to_date, 0);
  const std::string manifest = ReadFile(out + "/manifest.tsv");
  const auto mtime = fs::last_write_time(out + "/manifest.tsv");
  const GenerateSummary second = Generate(items, Options(out));
  EXPECT_EQ(second.rendered, 0);
  EXPECT_EQ(second.up_to_date, 8);
  EXPECT_EQ(ReadFile(out + "/manifest.tsv"), manifest);
  EXPECT_EQ(fs::last_write_time(out + "/manifest.tsv"), mtime);
  // One s level changed: its two stimuli (one per theta), nothing else.
  const GenerateSummary changed =
      Generate(Items(Small("[0.0, 0.05, 0.11]")), Options(out));
  EXPECT_EQ(changed.rendered, 2);
  EXPECT_EQ(changed.up_to_date, 6);
  // --force renders everything.
  GenerateOptions force = Options(out);
  force.force = true;
  EXPECT_EQ(Generate(items, force).rendered, 8);
  // No staging folder is left.
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  }
}

TEST(StimulusGenerateTest, AChangedTextureFileRendersItsStimuliAgain) {
  TempDir dir;
  const std::string texture = dir / "t.png";
  std::vector<float> pixels(32 * 32);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = (i % 7) / 7.0f;
  std::string error;
  ASSERT_TRUE(stimuli::WriteImage(texture, 32, 32, 1, pixels.data(),
                                  stimuli::SampleFormat::kUInt8, &error));
  std::string text = testing::SmallConstantProtocol();
  text.replace(text.find("builtin:plaster"), 15, "t.png");
  text += "[stimulus]\nsize_px = 16\n";
  const Protocol p = Load(text, dir / "p.toml");
  const std::vector<StimulusItem> items = Items(p);
  const std::string out = dir / "out";
  EXPECT_EQ(Generate(items, Options(out)).rendered, 8);
  // Rewritten with the same bytes: nothing to do.
  ASSERT_TRUE(stimuli::WriteImage(texture, 32, 32, 1, pixels.data(),
                                  stimuli::SampleFormat::kUInt8, &error));
  EXPECT_EQ(Generate(items, Options(out)).rendered, 0);
  pixels[5] = 1.0f;
  ASSERT_TRUE(stimuli::WriteImage(texture, 32, 32, 1, pixels.data(),
                                  stimuli::SampleFormat::kUInt8, &error));
  EXPECT_EQ(Generate(items, Options(out)).rendered, 8);
  // Another backend or format is another set of files.
  GenerateOptions tif = Options(out);
  tif.format = "tif";
  EXPECT_EQ(Generate(items, tif).rendered, 8);
}

TEST(StimulusGenerateTest, ShardsMergeIntoTheUnshardedSetByteForByte) {
  TempDir dir;
  const std::vector<StimulusItem> items = Items(Small());
  const std::string whole = dir / "whole";
  Generate(items, Options(whole));
  std::vector<std::string> dirs;
  int rendered = 0;
  for (int i = 1; i <= 3; ++i) {
    dirs.push_back(dir / ("shard" + std::to_string(i)));
    rendered += Generate(items, Options(dirs.back(), {i, 3})).rendered;
  }
  EXPECT_EQ(rendered, 8);
  const MergeSummary merged = MergeShardManifests(dirs, dir / "merged");
  ASSERT_EQ(merged.error, "");
  EXPECT_EQ(merged.rows, 8);
  EXPECT_EQ(merged.copied, 8);
  for (const auto& e : fs::directory_iterator(whole)) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(ReadFile(e.path().string()), ReadFile(dir / ("merged/" + name)))
        << name;
  }
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir / "merged")) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 8 + 2);

  // Refusals: a missing shard, another set, a table edited after the run,
  // an incomplete shard.
  MergeSummary m = MergeShardManifests({dirs[0], dirs[2]}, dir / "m1");
  EXPECT_TRUE(m.input_error);
  EXPECT_NE(m.error.find("shard 2/3 is missing"), std::string::npos) << m.error;
  const std::string other = dir / "other";
  Generate(Items(Small("[0.0, 0.05, 0.2]")), Options(other, {2, 3}));
  m = MergeShardManifests({dirs[0], other, dirs[2]}, dir / "m2");
  EXPECT_TRUE(m.input_error);
  EXPECT_NE(m.error.find("another stimulus set"), std::string::npos) << m.error;
  const std::string edited = dirs[1] + "/manifest-shard-2-of-3.tsv";
  const std::string saved = ReadFile(edited);
  WriteFile(edited, saved + "\n");
  m = MergeShardManifests(dirs, dir / "m3");
  EXPECT_NE(m.error.find("does not match its sidecar"), std::string::npos)
      << m.error;
  WriteFile(edited, saved);
  const std::string json = dirs[1] + "/manifest-shard-2-of-3.json";
  const std::string saved_json = ReadFile(json);
  std::string incomplete = saved_json;
  incomplete.replace(incomplete.find("\"complete\": true"), 16,
                     "\"complete\": false");
  WriteFile(json, incomplete);
  m = MergeShardManifests(dirs, dir / "m4");
  EXPECT_NE(m.error.find("incomplete"), std::string::npos) << m.error;
  WriteFile(json, saved_json);
  EXPECT_EQ(MergeShardManifests({whole}, dir / "m5").error.find("no shard"),
            whole.size() + 2);
  EXPECT_EQ(MergeShardManifests(dirs, dir / "m6").error, "");
  EXPECT_FALSE(fs::exists(dir / "m1/manifest.tsv"));
}

TEST(StimulusGenerateTest, ACancelledRunListsWhatItDidAndARerunCompletes) {
  TempDir dir;
  const std::vector<StimulusItem> items = Items(Small());
  const std::string out = dir / "out";
  std::atomic<bool> cancel{true};
  GenerateOptions o = Options(out);
  o.cancel = &cancel;
  const GenerateSummary stopped = GenerateStimuli(items, o);
  EXPECT_EQ(stopped.error, "");
  EXPECT_TRUE(stopped.cancelled);
  EXPECT_EQ(stopped.rendered, 0);
  EXPECT_NE(ReadFile(out + "/manifest.json").find("\"complete\": false"),
            std::string::npos);
  cancel = false;
  const GenerateSummary rest = Generate(items, o);
  EXPECT_FALSE(rest.cancelled);
  EXPECT_EQ(rest.rendered, 8);
  EXPECT_NE(ReadFile(out + "/manifest.json").find("\"complete\": true"),
            std::string::npos);
}

TEST(StimulusGenerateTest, BadInputIsAnInputError) {
  TempDir dir;
  const std::vector<StimulusItem> items = Items(Small());
  GenerateOptions o = Options(dir / "out");
  o.format = "no such";
  GenerateSummary s = GenerateStimuli(items, o);
  EXPECT_TRUE(s.input_error);
  EXPECT_NE(s.error.find("--format"), std::string::npos);
  o.format = "xyz";
  s = GenerateStimuli(items, o);
  EXPECT_TRUE(s.input_error);
  EXPECT_NE(s.error.find("--format xyz"), std::string::npos) << s.error;
  WriteFile(dir / "file", "x");
  o = Options(dir / "file/out");
  s = GenerateStimuli(items, o);
  EXPECT_TRUE(s.input_error);
  EXPECT_NE(s.error.find("--out"), std::string::npos) << s.error;
  o = Options(dir / "out2", Shard{4, 3});
  EXPECT_TRUE(GenerateStimuli(items, o).input_error);
  std::vector<StimulusItem> physical = items;
  physical[0].spec.mode = Mode::kPhysical;
  physical[0].spec.surface_preset = "low";
  physical[0].spec.object = "sphere";  // physical stimuli are planes only
  s = GenerateStimuli(physical, Options(dir / "out3"));
  EXPECT_NE(s.error.find("planes only"), std::string::npos) << s.error;
  EXPECT_FALSE(fs::exists(dir / "out3"));
}

}  // namespace
}  // namespace relief::protocols
