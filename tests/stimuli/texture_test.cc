// Textures: values as stored, colour reduction, cached statistics, built-in
// textures, and every kind of bad file as a one-line error.
#include "relief/stimuli/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "relief/stimuli/image_io.h"
#include "tests/stimuli/test_util.h"

namespace relief::stimuli {
namespace {

using relief::testing::TempDir;
using relief::testing::WriteBytes;
using relief::testing::WriteTestImage;

TexturePtr Gray(std::vector<double> v) {
  std::string error;
  const int n = int(v.size());
  auto t = Texture::FromGray("test", n, 1, std::move(v), SampleFormat::kFloat,
                             &error);
  EXPECT_TRUE(t) << error;
  return t;
}

TEST(TextureStatsTest, MedianOddAndEven) {
  EXPECT_DOUBLE_EQ(Gray({0.9, 0.1, 0.5})->Median(), 0.5);
  EXPECT_DOUBLE_EQ(Gray({0.9, 0.1, 0.5, 0.2})->Median(), 0.35);
  EXPECT_DOUBLE_EQ(Gray({0.4})->Median(), 0.4);
}

TEST(TextureStatsTest, QuantileLinearInterpolation) {
  auto t = Gray({0.0, 0.1, 0.2, 0.3, 0.4});
  EXPECT_DOUBLE_EQ(t->Quantile(0.0), 0.0);
  EXPECT_DOUBLE_EQ(t->Quantile(1.0), 0.4);
  EXPECT_DOUBLE_EQ(t->Quantile(0.1), 0.04);  // h = 0.4
  EXPECT_DOUBLE_EQ(t->Quantile(0.625), 0.25);
  EXPECT_DOUBLE_EQ(t->Mean(), 0.2);
}

TEST(TextureStatsTest, RankAtOrBelowIsTheInverseOfQ) {
  auto t = Gray({0.2, 0.2, 0.5, 0.7, 0.7, 0.7, 0.9});
  for (double v : {0.2, 0.5, 0.7, 0.9}) {
    const double p = t->RankAtOrBelow(v);
    EXPECT_LE(t->Quantile(p), v);  // at p, Q is still <= v
    if (p < 1) {
      EXPECT_GT(t->Quantile(p + 1e-9), v);  // just above, Q > v
    }
  }
  EXPECT_EQ(t->RankAtOrBelow(0.1), -1.0);
  EXPECT_EQ(t->RankAtOrBelow(0.9), 1.0);
}

TEST(TextureStatsTest, CountingSortMatchesSort) {
  std::vector<double> v;
  for (int i = 0; i < 1000; ++i) v.push_back(((i * 37) % 256) / 255.0);
  std::string error;
  auto a = Texture::FromGray("a", 1000, 1, v, SampleFormat::kUInt8, &error);
  auto b = Texture::FromGray("b", 1000, 1, v, SampleFormat::kFloat, &error);
  for (double p : {0.0, 0.05, 0.5, 0.333, 0.95, 1.0}) {
    EXPECT_EQ(a->Quantile(p), b->Quantile(p));
  }
}

// 8- and 16-bit gray textures keep counts per level instead of the sorted
// texels: every quantile and rank as the sorted values (a float texture of
// the same values) give them, bit for bit, gaps between levels and
// values between levels included.
TEST(TextureStatsTest, LevelCountsMatchTheSortedTexels) {
  for (const auto& [format, levels] :
       {std::pair{SampleFormat::kUInt8, 255.0},
        std::pair{SampleFormat::kUInt16, 65535.0}}) {
    std::vector<double> v;
    for (int i = 0; i < 3001; ++i) {
      v.push_back(
          std::floor(levels * std::pow((i * 7919 % 3001) / 3000.0, 2.0)) /
          levels);
    }
    std::string error;
    auto a = Texture::FromGray("a", 3001, 1, v, format, &error);
    auto b = Texture::FromGray("b", 3001, 1, v, SampleFormat::kFloat, &error);
    ASSERT_TRUE(a && b) << error;
    for (int k = 0; k <= 1000; ++k) {
      const double p = k / 1000.0;
      EXPECT_EQ(a->Quantile(p), b->Quantile(p)) << p;
    }
    for (int k = -2; k <= 258; ++k) {
      const double t = k / 256.0;  // mostly between levels
      EXPECT_EQ(a->RankAtOrBelow(t), b->RankAtOrBelow(t)) << t;
      const double level = std::clamp(k, 0, 255) / 255.0;
      EXPECT_EQ(a->RankAtOrBelow(level), b->RankAtOrBelow(level)) << level;
    }
    EXPECT_EQ(a->Median(), b->Median());
  }
}

TEST(TextureTest, RejectsBadValues) {
  std::string error;
  for (double bad :
       {-0.1, 1.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    EXPECT_FALSE(
        Texture::FromGray("x", 2, 1, {0.5, bad}, SampleFormat::kFloat, &error));
    EXPECT_NE(error.find("(1, 0)"), std::string::npos) << error;
  }
  EXPECT_FALSE(Texture::FromGray("x", 0, 0, {}, SampleFormat::kFloat, &error));
}

TEST(LoadTest, EightSixteenAndFloat) {
  TempDir dir;
  const std::vector<double> v = {0.0, 1.0 / 255, 0.5, 1.0};
  struct Case {
    std::string file, type;
    SampleFormat format;
  };
  for (const Case& c : {Case{"a.png", "uint8", SampleFormat::kUInt8},
                        Case{"b.png", "uint16", SampleFormat::kUInt16},
                        Case{"c.tif", "float", SampleFormat::kFloat},
                        Case{"d.exr", "float", SampleFormat::kFloat}}) {
    WriteTestImage(dir.File(c.file), 2, 2, 1, v, c.type);
    std::string error;
    auto t = LoadTexture(dir.File(c.file), {}, &error);
    ASSERT_TRUE(t) << error;
    EXPECT_EQ(t->format(), c.format) << c.file;
    EXPECT_EQ(t->width(), 2);
    EXPECT_FALSE(t->is_color());
    for (size_t i = 0; i < v.size(); ++i) {
      double expected = v[i];
      if (c.type == "uint8") expected = std::round(v[i] * 255) / 255;
      if (c.type == "uint16") expected = std::round(v[i] * 65535) / 65535;
      if (c.type == "float") expected = float(v[i]);
      EXPECT_EQ(t->gray()[i], expected) << c.file << " texel " << i;
    }
  }
}

TEST(LoadTest, RgbReducedWithRec709AlphaIgnored) {
  TempDir dir;
  // Two RGBA texels: alpha must not matter.
  WriteTestImage(dir.File("rgba.png"), 2, 1, 4,
                 {1.0, 0.0, 0.0, 0.0, 0.2, 0.4, 0.6, 1.0}, "uint8");
  std::string error;
  auto t = LoadTexture(dir.File("rgba.png"), {}, &error);
  ASSERT_TRUE(t) << error;
  ASSERT_TRUE(t->is_color());
  EXPECT_DOUBLE_EQ(t->gray()[0], 0.2126);
  const double r = 51 / 255.0, g = 102 / 255.0, b = 153 / 255.0;
  EXPECT_DOUBLE_EQ(t->gray()[1], 0.2126 * r + 0.7152 * g + 0.0722 * b);
}

TEST(LoadTest, GrayAlpha) {
  TempDir dir;
  WriteTestImage(dir.File("ga.png"), 2, 1, 2, {0.2, 0.0, 0.6, 1.0}, "uint8");
  std::string error;
  auto t = LoadTexture(dir.File("ga.png"), {}, &error);
  ASSERT_TRUE(t) << error;
  EXPECT_FALSE(t->is_color());
  EXPECT_DOUBLE_EQ(t->gray()[0], 51 / 255.0);
}

TEST(LoadTest, SrgbDecodeOption) {
  TempDir dir;
  WriteTestImage(dir.File("s.png"), 1, 1, 1, {0.5}, "uint8");
  std::string error;
  TextureLoadOptions options;
  options.decode_srgb = true;
  auto t = LoadTexture(dir.File("s.png"), options, &error);
  ASSERT_TRUE(t) << error;
  EXPECT_NEAR(t->gray()[0], std::pow((128 / 255.0 + 0.055) / 1.055, 2.4),
              1e-12);
}

// Without the cache a file is read anew each time (what the image fuzzer
// needs, as it rewrites one file for every input).
TEST(LoadTest, WithoutTheCacheAFileIsReadAgain) {
  TempDir dir;
  const std::string path = dir.File("c.png");
  WriteTestImage(path, 1, 1, 1, {0.2}, "uint8");
  std::string error;
  TextureLoadOptions options;
  options.use_cache = false;
  auto a = LoadTexture(path, options, &error);
  ASSERT_TRUE(a) << error;
  WriteTestImage(path, 1, 1, 1, {0.6}, "uint8");
  auto b = LoadTexture(path, options, &error);
  ASSERT_TRUE(b) << error;
  EXPECT_NE(a.get(), b.get());
  EXPECT_DOUBLE_EQ(b->gray()[0], 153 / 255.0);
  auto c = LoadTexture(path, {}, &error);  // cached from now on
  auto d = LoadTexture(path, {}, &error);
  EXPECT_EQ(c.get(), d.get());
}

// Each bad file: nullptr, and a single line naming the file.
void ExpectOneLineError(const std::string& path, const std::string& needle) {
  std::string error;
  auto t = LoadTexture(path, {}, &error);
  EXPECT_FALSE(t) << path;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_NE(error.find(needle), std::string::npos) << error;
}

TEST(BadInputTest, MissingTruncatedTextAndDirectory) {
  TempDir dir;
  ExpectOneLineError(dir.File("missing.png"), "no such file");
  WriteBytes(dir.File("text.png"), "this is not an image\n");
  ExpectOneLineError(dir.File("text.png"), "cannot read");
  WriteTestImage(dir.File("full.png"), 64, 64, 1,
                 std::vector<double>(64 * 64, 0.5), "uint8");
  const std::string bytes = relief::testing::ReadBytes(dir.File("full.png"));
  WriteBytes(dir.File("trunc.png"), bytes.substr(0, bytes.size() / 2));
  ExpectOneLineError(dir.File("trunc.png"), "cannot read");
  WriteBytes(dir.File("empty.png"), "");
  ExpectOneLineError(dir.File("empty.png"), "cannot read");
  ExpectOneLineError(dir.path().string(), "folder");
}

TEST(BadInputTest, ZeroAndAbsurdDimensions) {
  TempDir dir;
  WriteBytes(dir.File("zero.png"), relief::testing::PngHeader(0, 0));
  ExpectOneLineError(dir.File("zero.png"), "zero.png");
  WriteBytes(dir.File("huge.png"),
             relief::testing::PngHeader(2000000000, 2000000000));
  ExpectOneLineError(dir.File("huge.png"), "huge.png");
  WriteBytes(dir.File("big.png"), relief::testing::PngHeader(60000, 60000));
  ExpectOneLineError(dir.File("big.png"), "exceeds the limit");
}

TEST(BadInputTest, NonFiniteAndNegativeFloatTexels) {
  TempDir dir;
  for (double bad :
       {std::nan(""), std::numeric_limits<double>::infinity(), -0.25}) {
    const std::string path =
        dir.File("bad" + std::to_string(int(bad)) + ".exr");
    WriteTestImage(path, 2, 2, 1, {0.5, 0.5, bad, 0.5}, "float");
    ExpectOneLineError(path, "(0, 1)");
  }
}

TEST(BuiltinTest, DeterministicAndCached) {
  std::string error;
  auto plaster = LoadTexture("builtin:plaster", {}, &error);
  ASSERT_TRUE(plaster) << error;
  EXPECT_EQ(plaster->width(), 512);
  EXPECT_EQ(plaster->format(), SampleFormat::kUInt8);
  EXPECT_EQ(LoadTexture("builtin:plaster", {}, &error), plaster);  // cached
  // Pinned content: a change to the generator must be deliberate.
  uint64_t hash = 1469598103934665603ull;
  for (double v : plaster->gray()) {
    hash = (hash ^ uint64_t(std::lround(v * 255))) * 1099511628211ull;
  }
  EXPECT_EQ(hash, RELIEF_PLASTER_HASH) << "new hash " << hash;
  EXPECT_NEAR(plaster->Median(), 0.549, 0.01);
  // builtin:gaussian is an alias of the physical reference's low preset at
  // 40 degrees (tests/stimuli/reference_test.cc covers its content).
  auto gaussian = LoadTexture("builtin:gaussian", {}, &error);
  ASSERT_TRUE(gaussian) << error;
  EXPECT_EQ(gaussian, LoadTexture("builtin:gaussian-low", {}, &error));
  EXPECT_NEAR(gaussian->Median(), 0.61, 0.02);
  EXPECT_FALSE(LoadTexture("builtin:nothing", {}, &error));
  EXPECT_NE(error.find("builtin:plaster"), std::string::npos) << error;
}

}  // namespace
}  // namespace relief::stimuli
