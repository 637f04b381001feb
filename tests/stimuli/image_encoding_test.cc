// Images encoded for a display (relief/stimuli/image_encoding.h): the
// written PNG decoded by reading its chunk bytes here and applying the tag
// (gAMA power, sRGB decoding, the ICC profile's curve) gives back the
// intended linear luminance; the tags and their values; bad --encode values
// and calibration files; and `relief stimuli --encode` / `relief render
// --encode` through the executable (hashes, manifest, sidecar, export,
// statistics of the linear values, default files unchanged).
#include "relief/stimuli/image_encoding.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/png_tags.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

using testing::DecodeTagged;
using testing::IccProfile;
using testing::ParseIcc;
using testing::PngTags;
using testing::ReadPngTags;
using testing::TempDir;

ImageEncoding MustParse(const std::string& spec) {
  Result<ImageEncoding> e = ImageEncoding::Parse(spec);
  EXPECT_TRUE(e.ok()) << spec << ": " << e.status().message();
  return e.ok() ? *e : ImageEncoding();
}

std::string WriteText(const TempDir& dir, const std::string& name,
                      const std::string& text) {
  const std::string path = dir.File(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// A 9-point table of a display with gamma about 2.3, black 0.4 cd/m².
const char kTable[] =
    "# measured with a photometer\n"
    "value\tcd_m2\n"
    "0\t0.4\n32\t1.1\n64\t4.2\n96\t10.3\n128\t19.8\n160\t33.5\n"
    "192\t51.6\n224\t74.9\n255\t103.2\n";

// The written file decoded with its tags, as relative luminance of the
// display's range, at each of `n` ramp values t = k / (n - 1); returns the
// largest |decoded - t| in 1/255 units.
double RampError(const ImageEncoding& e, SampleFormat format, int n,
                 const TempDir& dir, PngTags* tags_out = nullptr) {
  std::vector<float> ramp(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) ramp[size_t(k)] = float(double(k) / (n - 1));
  const std::string path = dir.File("ramp.png");
  ImageWriteOptions options;
  options.encoding = &e;
  options.durability = Durability::kNoSync;
  const Status written =
      WriteImageFile(path, n, 1, 1, ramp.data(), format, options);
  EXPECT_TRUE(written.ok()) << written.message();
  const PngTags tags = ReadPngTags(path);
  if (tags_out) *tags_out = tags;
  IccProfile icc;
  if (!tags.icc.empty()) icc = ParseIcc(tags.icc);
  Image image;
  EXPECT_TRUE(ReadImageFile(path, {}, &image).ok());
  double lo = 0, hi = 1;
  if (e.kind() == ImageEncoding::Kind::kCalibration) {
    lo = e.table().front().second;
    hi = e.table().back().second;
  }
  double worst = 0;
  for (int k = 0; k < n; ++k) {
    const double v = image.Value(size_t(k));
    // The tag gives luminance relative to white; relative to the range:
    const double white_relative =
        DecodeTagged(tags, tags.icc.empty() ? nullptr : &icc, v);
    const double t = (white_relative * hi - lo) / (hi - lo);
    worst = std::max(worst, std::fabs(t - double(ramp[size_t(k)])) * 255.0);
  }
  return worst;
}

TEST(ImageEncodingTest, DecodedWithItsTagTheFileGivesTheIntendedLuminance) {
  TempDir dir;
  const std::string table = WriteText(dir, "cal.tsv", kTable);
  struct Case {
    std::string spec;
    double max_8bit;  // in 1/255 of the range
  };
  // 8 bits: half a step times the transfer's steepest slope (near white
  // for gamma and sRGB: 0.5 x 2.2 = 1.1, 0.5 x 2.4 / 1.055 = 1.14; the
  // table's steepest segment, 224..255, 0.5 x 28.3 / 102.8 x 255 / 31 =
  // 1.13); relief run, which rounds its drive to 8 bits the same way,
  // shows the same (tests/run/image_encoding_run_test.cc).
  const std::vector<Case> cases = {{"linear", 0.5},
                                   {"gamma:1.8", 0.5 * 1.8},
                                   {"gamma:2.2", 0.5 * 2.2},
                                   {"gamma:2.6", 0.5 * 2.6},
                                   {"srgb", 0.5 * 2.4 / 1.055},
                                   {"calibration:" + table, 1.14}};
  for (const Case& c : cases) {
    const ImageEncoding e = MustParse(c.spec);
    const double err16 = RampError(e, SampleFormat::kUInt16, 4096, dir);
    const double err8 = RampError(e, SampleFormat::kUInt8, 4096, dir);
    std::printf("%-24s max error 16-bit %.4f/255, 8-bit %.4f/255\n",
                e.Name().substr(0, 24).c_str(), err16, err8);
    EXPECT_LT(err16, 0.02) << c.spec;  // well within 1/255
    EXPECT_LE(err8, c.max_8bit + 1e-3) << c.spec;
    EXPECT_GT(err8, 0.2) << c.spec;  // 8 bits do quantise: the check bites
  }
}

TEST(ImageEncodingTest, TheTagsAndTheirValues) {
  TempDir dir;
  PngTags tags;
  RampError(ImageEncoding(), SampleFormat::kUInt8, 16, dir, &tags);
  EXPECT_EQ(tags.chunks, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));

  RampError(MustParse("linear"), SampleFormat::kUInt16, 16, dir, &tags);
  EXPECT_EQ(tags.chunks,
            (std::vector<std::string>{"IHDR", "gAMA", "IDAT", "IEND"}));
  EXPECT_EQ(tags.gama, 100000u);
  EXPECT_EQ(tags.bit_depth, 16);

  RampError(MustParse("gamma:2.2"), SampleFormat::kUInt8, 16, dir, &tags);
  EXPECT_EQ(tags.gama, 45455u);
  EXPECT_EQ(tags.bit_depth, 8);
  RampError(MustParse("gamma:0.5"), SampleFormat::kUInt8, 16, dir, &tags);
  EXPECT_EQ(tags.gama, 200000u);

  RampError(MustParse("srgb"), SampleFormat::kUInt8, 16, dir, &tags);
  EXPECT_EQ(tags.chunks, (std::vector<std::string>{"IHDR", "sRGB", "gAMA",
                                                   "cHRM", "IDAT", "IEND"}));
  EXPECT_EQ(tags.srgb_intent, 0);  // perceptual
  EXPECT_EQ(tags.gama, 45455u);
  ASSERT_TRUE(tags.chrm.has_value());
  EXPECT_EQ(*tags.chrm, (std::array<uint32_t, 8>{31270, 32900, 64000, 33000,
                                                 30000, 60000, 15000, 6000}));
  EXPECT_TRUE(tags.crc_ok);

  const std::string table = WriteText(dir, "cal.tsv", kTable);
  const ImageEncoding cal = MustParse("calibration:" + table);
  RampError(cal, SampleFormat::kUInt8, 16, dir, &tags);
  EXPECT_EQ(tags.chunks,
            (std::vector<std::string>{"IHDR", "iCCP", "IDAT", "IEND"}));
  EXPECT_FALSE(tags.gama.has_value());  // iCCP alone: no sRGB, no gAMA
  EXPECT_EQ(tags.icc_name, "Relief display calibration");
  EXPECT_TRUE(tags.crc_ok);
  const IccProfile icc = ParseIcc(tags.icc);
  EXPECT_EQ(icc.size, tags.icc.size());
  EXPECT_EQ(icc.version >> 24, 2u);
  EXPECT_EQ(icc.device_class, "mntr");
  EXPECT_EQ(icc.color_space, "GRAY");
  EXPECT_EQ(icc.pcs, "XYZ ");
  EXPECT_EQ(icc.signature, "acsp");
  EXPECT_EQ(icc.tags,
            (std::vector<std::string>{"desc", "wtpt", "kTRC", "cprt"}));
  EXPECT_EQ(icc.description,
            "Relief display calibration (9 points, 0.4-103.2 cd/m2)");
  // The curve: the table's forward transfer at the 256 digital values,
  // relative to its white.
  ASSERT_EQ(icc.curve.size(), 256u);
  EXPECT_EQ(icc.curve[0], std::lround(65535 * 0.4 / 103.2));
  EXPECT_EQ(icc.curve[128], std::lround(65535 * 19.8 / 103.2));
  EXPECT_EQ(icc.curve[48], std::lround(65535 * (1.1 + 4.2) / 2 / 103.2));
  EXPECT_EQ(icc.curve[255], 65535);

  // Colour images get an RGB profile with the same curve on each channel.
  const std::vector<float> rgb(3 * 4, 0.5f);
  ImageWriteOptions options;
  options.encoding = &cal;
  ASSERT_TRUE(WriteImageFile(dir.File("rgb.png"), 2, 2, 3, rgb.data(),
                             SampleFormat::kUInt8, options)
                  .ok());
  const IccProfile rgb_icc = ParseIcc(ReadPngTags(dir.File("rgb.png")).icc);
  EXPECT_EQ(rgb_icc.color_space, "RGB ");
  EXPECT_TRUE(rgb_icc.rgb_curves_equal);
  EXPECT_EQ(rgb_icc.curve, icc.curve);
  EXPECT_EQ(rgb_icc.tags,
            (std::vector<std::string>{"desc", "wtpt", "rXYZ", "gXYZ", "bXYZ",
                                      "rTRC", "gTRC", "bTRC", "cprt"}));

  // Only PNG files carry the tags.
  const Status tif = WriteImageFile(dir.File("x.pgm"), 2, 2, 1, rgb.data(),
                                    SampleFormat::kUInt8, options);
  EXPECT_EQ(tif.code(), StatusCode::kInvalidInput);
}

TEST(ImageEncodingTest, WithoutAnEncodingTheBytesAreUnchanged) {
  TempDir dir;
  std::vector<float> ramp(300);
  for (size_t k = 0; k < ramp.size(); ++k) ramp[k] = float(k) / 299.0f;
  const ImageEncoding none;
  ImageWriteOptions with;
  with.encoding = &none;
  ASSERT_TRUE(WriteImageFile(dir.File("a.png"), 300, 1, 1, ramp.data(),
                             SampleFormat::kUInt8)
                  .ok());
  ASSERT_TRUE(WriteImageFile(dir.File("b.png"), 300, 1, 1, ramp.data(),
                             SampleFormat::kUInt8, with)
                  .ok());
  EXPECT_EQ(testing::ReadBytes(dir.File("a.png")),
            testing::ReadBytes(dir.File("b.png")));
  // "linear" stores the same samples, with a gAMA chunk.
  const ImageEncoding linear = ImageEncoding::Linear();
  with.encoding = &linear;
  ASSERT_TRUE(WriteImageFile(dir.File("c.png"), 300, 1, 1, ramp.data(),
                             SampleFormat::kUInt8, with)
                  .ok());
  Image a, c;
  ASSERT_TRUE(ReadImageFile(dir.File("a.png"), {}, &a).ok());
  ASSERT_TRUE(ReadImageFile(dir.File("c.png"), {}, &c).ok());
  EXPECT_EQ(a.u8, c.u8);
  EXPECT_NE(testing::ReadBytes(dir.File("a.png")),
            testing::ReadBytes(dir.File("c.png")));
}

TEST(ImageEncodingTest, ParsesAndNames) {
  TempDir dir;
  EXPECT_EQ(MustParse("linear").Name(), "linear");
  EXPECT_EQ(MustParse("srgb").Name(), "srgb");
  EXPECT_EQ(MustParse("gamma:2.2").Name(), "gamma:2.2");
  EXPECT_EQ(MustParse("gamma:5").gamma(), 5.0);
  EXPECT_NEAR(MustParse("gamma:2.2").Encode(0.5), std::pow(0.5, 1 / 2.2),
              1e-15);
  EXPECT_NEAR(SrgbEncode(0.5), 0.735356983, 1e-9);
  EXPECT_NEAR(SrgbDecode(SrgbEncode(0.2)), 0.2, 1e-12);
  // CSV with a header and CRLF, TSV, spaces: the same table.
  const std::string csv =
      WriteText(dir, "a.csv", "value,cd_m2\r\n0,0.5\r\n128,20\r\n255,120\r\n");
  const std::string spaces = WriteText(
      dir, "b.txt", "\xEF\xBB\xBF# comment\n\n0  0.5\n128 20\n255 120");
  const ImageEncoding a = MustParse("calibration:" + csv);
  const ImageEncoding b = MustParse("calibration:" + spaces);
  EXPECT_EQ(a.TableText(), "0=0.5,128=20,255=120");
  EXPECT_EQ(a.Key(), b.Key());  // the table, not the file, changes the images
  EXPECT_NE(a.Name(), b.Name());
  EXPECT_EQ(a.Name(), "calibration:" + csv);
  // The inverse at lo + t (hi - lo): t = 0.5 wants 60.25 cd/m², between 20
  // (128) and 120 (255).
  EXPECT_NEAR(a.Encode(0.5) * 255, 128 + (60.25 - 20) / 100 * 127, 1e-9);
  EXPECT_NEAR(a.Decode(a.Encode(0.5)) * 120, 60.25, 1e-9);
}

TEST(ImageEncodingTest, BadValuesAndFilesAreOneLineErrors) {
  TempDir dir;
  auto error = [](const std::string& spec) {
    const Result<ImageEncoding> e = ImageEncoding::Parse(spec);
    EXPECT_FALSE(e.ok()) << spec;
    EXPECT_EQ(e.ok() ? StatusCode::kOk : e.status().code(),
              StatusCode::kInvalidInput);
    const std::string m = e.ok() ? "" : e.status().message();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  };
  EXPECT_EQ(error("gamma:0"), "'gamma:0': the gamma must be in [0.5, 5]");
  EXPECT_EQ(error("gamma:5.5"), "'gamma:5.5': the gamma must be in [0.5, 5]");
  EXPECT_EQ(error("gamma:x"), "'gamma:x': the gamma is not a number");
  EXPECT_EQ(error("gamma:"), "'gamma:': the gamma is not a number");
  EXPECT_EQ(error("sRGB"),
            "'sRGB' is not linear, gamma:G, srgb or calibration:FILE");
  EXPECT_EQ(error("calibration:"),
            "'calibration:' needs a file: calibration:FILE");
  const std::string missing = dir.File("missing.tsv");
  EXPECT_EQ(error("calibration:" + missing),
            "calibration:" + missing + ": no such file");
  auto file_error = [&](const std::string& text) {
    return error("calibration:" + WriteText(dir, "t.tsv", text));
  };
  const std::string t = "calibration:" + dir.File("t.tsv");
  EXPECT_EQ(file_error("0 0.5\n128 20\n200 10\n255 120\n"),
            t + ":3: the luminances must increase strictly (20 then 10 cd/m2 "
                "at digital values 128 and 200)");
  EXPECT_EQ(file_error("0 0.5\n128 20\n128 30\n255 120\n"),
            t + ":3: the digital values must increase strictly (128 then "
                "128)");
  EXPECT_EQ(file_error("0 0.5\n300 20\n"),
            t + ":2: digital value '300' is not a whole number in 0..255");
  EXPECT_EQ(file_error("0 0.5\n12.5 20\n"),
            t + ":2: digital value '12.5' is not a whole number in 0..255");
  EXPECT_EQ(file_error("0 0.5\n255 abc\n"),
            t + ":2: luminance 'abc' is not a number (cd/m2)");
  EXPECT_EQ(file_error("0 0.5 1\n"),
            t + ":1: expected two numbers, a digital value 0..255 and its "
                "luminance in cd/m2; got '0 0.5 1'");
  EXPECT_EQ(file_error("0 0.5\n255 200000\n"),
            t + ":2: luminance 200000 is outside [0, 100000] cd/m2");
  EXPECT_EQ(file_error("0 0.5\n"),
            t + ": a calibration table has 2 to 256 pairs, not 1");
  EXPECT_EQ(file_error("1 0.5\n255 100\n"),
            t + ": a calibration table must start at digital value 0 and "
                "end at 255");
}

// --- Through the executable.

using testing::RunRelief;

std::string Slurp(const std::string& path) { return testing::ReadBytes(path); }

// The manifest's rows as maps from column to value.
std::vector<std::map<std::string, std::string>> Rows(const std::string& tsv) {
  std::vector<std::map<std::string, std::string>> rows;
  std::istringstream in(Slurp(tsv));
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::string x;
    std::istringstream s(l);
    while (std::getline(s, x, '\t')) f.push_back(x);
    return f;
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = split(line);
      continue;
    }
    const std::vector<std::string> f = split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < f.size(); ++i) {
      row[header[i]] = f[i];
    }
    rows.push_back(row);
  }
  return rows;
}

const char kGrid[] = "--grid 'theta=30,70;object=plane,sphere' --size 24x24";

TEST(StimuliEncodeCliTest, EncodedSetsDecodeToTheLinearOnesWithTheSameStats) {
  TempDir dir;
  const std::string table = WriteText(dir, "cal.tsv", kTable);
  const std::string base = std::string("stimuli ") + kGrid + " --quiet ";
  // The reference: the linear values at 16 bits.
  const std::string ref = dir.File("ref");
  ASSERT_EQ(
      RunRelief(base + "--encode linear --bit-depth 16 --out " + ref).status,
      0);
  const std::string plain = dir.File("plain");
  ASSERT_EQ(RunRelief(base + "--out " + plain).status, 0);
  const auto ref_rows = Rows(ref + "/manifest.tsv");
  const auto plain_rows = Rows(plain + "/manifest.tsv");
  ASSERT_EQ(ref_rows.size(), 4u);
  // Without --encode: no tag, no image_encoding in the sidecar.
  for (const auto& row : plain_rows) {
    const PngTags tags = ReadPngTags(plain + "/" + row.at("file"));
    EXPECT_FALSE(tags.gama || tags.srgb_intent || !tags.icc.empty());
  }
  EXPECT_EQ(Slurp(plain + "/manifest.json").find("image_encoding"),
            std::string::npos);

  for (const std::string& spec : std::vector<std::string>{
           "linear", "gamma:2.2", "srgb", "calibration:" + table}) {
    for (const int bits : {8, 16}) {
      SCOPED_TRACE(spec + " at " + std::to_string(bits) + " bits");
      const std::string out = dir.File("enc" + std::to_string(bits));
      const std::string args = base + "--encode " + spec + " --bit-depth " +
                               std::to_string(bits) + " --out " + out;
      const testing::CommandResult run = RunRelief(args);
      ASSERT_EQ(run.status, 0) << run.err;
      const auto rows = Rows(out + "/manifest.tsv");
      ASSERT_EQ(rows.size(), ref_rows.size());
      const ImageEncoding e = MustParse(spec);
      double lo = 0, hi = 1;
      if (e.kind() == ImageEncoding::Kind::kCalibration) {
        lo = e.table().front().second;
        hi = e.table().back().second;
      }
      double worst = 0;
      for (size_t r = 0; r < rows.size(); ++r) {
        // The statistics are those of the linear values.
        for (const auto& [column, value] : ref_rows[r]) {
          if (column == "file" || column == "input_hash" ||
              column == "file_bytes" || column == "file_sha256") {
            continue;
          }
          EXPECT_EQ(rows[r].at(column), value) << column;
        }
        EXPECT_EQ(rows[r].at("file"), ref_rows[r].at("file"));
        if (spec != "linear" || bits != 16) {  // (the reference's own flags)
          EXPECT_NE(rows[r].at("input_hash"), ref_rows[r].at("input_hash"));
        }
        const std::string path = out + "/" + rows[r].at("file");
        const PngTags tags = ReadPngTags(path);
        EXPECT_EQ(tags.bit_depth, bits);
        IccProfile icc;
        if (!tags.icc.empty()) icc = ParseIcc(tags.icc);
        Image encoded, linear;
        ASSERT_TRUE(ReadImageFile(path, {}, &encoded).ok());
        ASSERT_TRUE(
            ReadImageFile(ref + "/" + ref_rows[r].at("file"), {}, &linear)
                .ok());
        ASSERT_EQ(encoded.sample_count(), linear.sample_count());
        for (size_t i = 0; i < encoded.sample_count(); ++i) {
          const double y = DecodeTagged(tags, tags.icc.empty() ? nullptr : &icc,
                                        encoded.Value(i));
          const double t = (y * hi - lo) / (hi - lo);
          worst = std::max(worst, std::fabs(t - linear.Value(i)) * 255);
        }
      }
      std::printf("relief stimuli --encode %s --bit-depth %d: max %.4f/255\n",
                  e.Name().substr(0, 20).c_str(), bits, worst);
      EXPECT_LT(worst, bits == 16 ? 0.05 : 1.15);
      // The sidecar says how.
      const nlohmann::json info =
          nlohmann::json::parse(Slurp(out + "/manifest.json"));
      EXPECT_EQ(info["generator"]["image_encoding"], e.Name());
      EXPECT_EQ(info["generator"]["bit_depth"], std::to_string(bits));
      // The same encoding again: up to date.
      const testing::CommandResult again =
          RunRelief(std::string("stimuli ") + kGrid + " --encode " + spec +
                    " --bit-depth " + std::to_string(bits) + " --out " + out);
      ASSERT_EQ(again.status, 0) << again.err;
      EXPECT_NE(again.out.find("0 rendered, 4 up to date"), std::string::npos)
          << again.out;
    }
  }
}

TEST(StimuliEncodeCliTest, ChangingTheEncodingRendersAgain) {
  TempDir dir;
  const std::string out = dir.File("set");
  const std::string base = std::string("stimuli ") + kGrid + " --out " + out;
  ASSERT_EQ(RunRelief(base).status, 0);
  const std::string plain = Slurp(out + "/manifest.tsv");
  testing::CommandResult r = RunRelief(base + " --encode gamma:2.2");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("4 rendered, 0 up to date"), std::string::npos) << r.out;
  r = RunRelief(base + " --encode gamma:2.4");
  EXPECT_NE(r.out.find("4 rendered, 0 up to date"), std::string::npos) << r.out;
  r = RunRelief(base + " --encode gamma:2.4");
  EXPECT_NE(r.out.find("0 rendered, 4 up to date"), std::string::npos) << r.out;
  // Back to the default: rendered again, and the very same manifest.
  r = RunRelief(base);
  EXPECT_NE(r.out.find("4 rendered, 0 up to date"), std::string::npos) << r.out;
  EXPECT_EQ(Slurp(out + "/manifest.tsv"), plain);
}

TEST(StimuliEncodeCliTest, BadSpecsExitTwoWithOneLine) {
  TempDir dir;
  WriteText(dir, "bad.tsv", "0 0.5\n128 20\n100 30\n255 120\n");
  const std::string out = dir.File("out");
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"--encode gamma:0", "--encode 'gamma:0': the gamma must be in [0.5, 5]"},
      {"--encode gamma:x", "--encode 'gamma:x': the gamma is not a number"},
      {"--encode calibration:missing.tsv",
       "--encode calibration:missing.tsv: no such file"},
      {"--encode calibration:bad.tsv",
       "--encode calibration:bad.tsv:3: the digital values must increase "
       "strictly (128 then 100)"},
      {"--encode srgb --format tif",
       "--encode srgb writes PNG files only (their tags declare the "
       "encoding), not .tif"},
      {"--bit-depth 12", "--bit-depth 12 is not 8 or 16"},
  };
  for (const Case& c : cases) {
    const testing::CommandResult r = RunRelief(
        "stimuli --grid theta=30 --size 8x8 --out " + out + " " + c.args, "",
        "cd " + dir.path().string() + " && ");
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_EQ(r.err, "relief stimuli: " + c.message + "\n") << c.args;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
  const testing::CommandResult r = RunRelief(
      "render --size 8x8 --encode gamma:9 --out " + dir.File("x.png"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err,
            "relief render: --encode 'gamma:9': the gamma must be in [0.5, "
            "5]\n");
}

TEST(StimuliEncodeCliTest, RenderWritesTheSameEncodedFileAsStimuli) {
  TempDir dir;
  const std::string png = dir.File("one.png");
  const testing::CommandResult r = RunRelief(
      "render --size 24x24 --theta 30 --encode srgb --bit-depth 16 --out " +
      png + " --stats " + dir.File("one.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  const PngTags tags = ReadPngTags(png);
  EXPECT_EQ(tags.srgb_intent, 0);
  EXPECT_EQ(tags.bit_depth, 16);
  const nlohmann::json stats =
      nlohmann::json::parse(Slurp(dir.File("one.json")));
  EXPECT_EQ(stats["image_encoding"], "srgb");
  ASSERT_EQ(RunRelief("stimuli --grid theta=30 --size 24x24 --quiet --encode "
                      "srgb --bit-depth 16 --out " +
                      dir.File("set"))
                .status,
            0);
  const auto rows = Rows(dir.File("set") + "/manifest.tsv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(Slurp(dir.File("set") + "/" + rows[0].at("file")), Slurp(png));
}

}  // namespace
}  // namespace relief::stimuli
