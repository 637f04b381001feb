// The runner's display-free arithmetic (app/presentation.h): the display
// transfer (gamma, calibration table, dithering), dropped frames, the
// refresh estimate, the sync test, the photodiode marker, key names,
// simulated observer indices.
#include "app/presentation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

namespace relief::app {
namespace {

TEST(DisplayTransferTest, GammaIsTheInversePower) {
  const DisplayTransfer t = DisplayTransfer::Gamma(2.2);
  EXPECT_EQ(t.kind(), DisplayTransfer::Kind::kGamma);
  EXPECT_DOUBLE_EQ(t.Map(0), 0);
  EXPECT_DOUBLE_EQ(t.Map(1), 1);
  EXPECT_NEAR(t.Map(0.5), std::pow(0.5, 1 / 2.2), 1e-15);
  EXPECT_NEAR(t.Luminance(t.Map(0.3)), 0.3, 1e-12);
  // The background of a default protocol: 0.5 shows as drive 186/255.
  EXPECT_EQ(t.Quantize(t.Map(0.5), 0, 0), 186);
  // Out of range and NaN are clamped, never NaN.
  EXPECT_DOUBLE_EQ(t.Map(-0.5), 0);
  EXPECT_DOUBLE_EQ(t.Map(7), 1);
  EXPECT_DOUBLE_EQ(t.Map(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(t.Quantize(std::numeric_limits<double>::quiet_NaN(), 1, 2), 0);
}

TEST(DisplayTransferTest, FromDisplayFollowsTheProtocol) {
  protocols::DisplaySettings d;  // default gamma 2.2
  EXPECT_EQ(DisplayTransfer::FromDisplay(d).kind(),
            DisplayTransfer::Kind::kGamma);
  EXPECT_EQ(DisplayTransfer::FromDisplay(d).Description(), "gamma 2.2");
  d.gamma.reset();
  EXPECT_EQ(DisplayTransfer::FromDisplay(d).kind(),
            DisplayTransfer::Kind::kIdentity);
  d.calibration = {{0, 0.5}, {255, 120}};
  d.dither_bits = 10;
  const DisplayTransfer t = DisplayTransfer::FromDisplay(d);
  EXPECT_EQ(t.kind(), DisplayTransfer::Kind::kCalibration);
  EXPECT_EQ(t.dither_bits(), 10);
  EXPECT_EQ(t.Description(),
            "calibration table (2 points, 0.5-120 cd/m2), dithering to 10 "
            "bits");
}

TEST(DisplayTransferTest, CalibrationTableIsInverted) {
  // A display brighter in its upper half than a straight line.
  const DisplayTransfer t =
      DisplayTransfer::Calibration({{0, 1}, {64, 5}, {128, 21}, {255, 101}});
  ASSERT_EQ(t.kind(), DisplayTransfer::Kind::kCalibration);
  EXPECT_DOUBLE_EQ(t.Map(0), 0);
  EXPECT_DOUBLE_EQ(t.Map(1), 1);
  // Linear 0.2 wants 1 + 0.2 * 100 = 21 cd/m2: exactly the point at 128.
  EXPECT_NEAR(t.Map(0.2), 128 / 255.0, 1e-12);
  // Halfway between points, in luminance: halfway in drive.
  EXPECT_NEAR(t.Map(0.02), 32 / 255.0, 1e-12);  // 3 cd/m2
  double last = -1;
  for (int i = 0; i <= 1000; ++i) {
    const double v = i / 1000.0;
    const double drive = t.Map(v);
    EXPECT_GT(drive, last);
    last = drive;
    // The luminance shown is the one asked for.
    EXPECT_NEAR(t.Luminance(drive), 1 + 100 * v, 1e-9) << v;
  }
  const std::vector<float> table = t.Table(5);
  ASSERT_EQ(table.size(), 5u);
  EXPECT_FLOAT_EQ(table[0], 0);
  EXPECT_FLOAT_EQ(table[4], 1);
  EXPECT_FLOAT_EQ(table[2], float(t.Map(0.5)));
}

TEST(DisplayTransferTest, BadTablesFallBackToIdentity) {
  EXPECT_EQ(DisplayTransfer::Calibration({{0, 1}}).kind(),
            DisplayTransfer::Kind::kIdentity);
  EXPECT_EQ(DisplayTransfer::Calibration({{0, 5}, {128, 4}, {255, 9}}).kind(),
            DisplayTransfer::Kind::kIdentity);
  EXPECT_EQ(DisplayTransfer::Calibration({{1, 0}, {255, 9}}).kind(),
            DisplayTransfer::Kind::kIdentity);
}

TEST(DisplayTransferTest, DitheringKeepsTheFineValueOnAverage) {
  DisplayTransfer plain = DisplayTransfer::Identity();
  EXPECT_EQ(plain.Quantize(0.5, 0, 0), 128);  // round(127.5)
  EXPECT_EQ(plain.Quantize(100.3 / 255, 3, 1), 100);
  DisplayTransfer t = DisplayTransfer::Identity();
  t.WithDither(12);
  ASSERT_EQ(t.dither_bits(), 12);
  for (double drive : {0.0, 0.1234, 100.25 / 255, 0.5, 0.77777, 1.0}) {
    const double levels = 4095;
    const double fine = std::round(drive * levels) / levels * 255;
    double sum = 0;
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 4; ++x) {
        const int v = t.Quantize(drive, x + 8, y + 4);
        EXPECT_TRUE(v == int(std::floor(fine)) ||
                    v == int(std::floor(fine)) + 1)
            << drive << " " << v;
        sum += v;
      }
    }
    EXPECT_NEAR(sum / 16, fine, 1.0 / 16 + 1e-12) << drive;
  }
  EXPECT_EQ(t.WithDither(8).dither_bits(), 0);  // 9..16 only
  std::set<double> thresholds;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) thresholds.insert(BayerThreshold(x, y));
  }
  EXPECT_EQ(thresholds.size(), 16u);
  EXPECT_DOUBLE_EQ(*thresholds.begin(), 0.5 / 16);
  EXPECT_DOUBLE_EQ(BayerThreshold(-1, -1), BayerThreshold(3, 3));
}

TEST(FrameTimingTest, DroppedFramesCountTheExcess) {
  const double p = 1.0 / 60;
  EXPECT_EQ(DroppedFrames(p, p), 0);
  EXPECT_EQ(DroppedFrames(1.4 * p, p), 0);
  EXPECT_EQ(DroppedFrames(1.5 * p, p), 0);
  EXPECT_EQ(DroppedFrames(1.6 * p, p), 1);
  EXPECT_EQ(DroppedFrames(2 * p, p), 1);
  EXPECT_EQ(DroppedFrames(3.1 * p, p), 2);
  EXPECT_EQ(DroppedFrames(10 * p, p), 9);
  EXPECT_EQ(DroppedFrames(0.2 * p, p), 0);
  EXPECT_EQ(DroppedFrames(std::numeric_limits<double>::quiet_NaN(), p), 0);
  EXPECT_EQ(DroppedFrames(1, 0), 0);
  EXPECT_EQ(DroppedFrames(-1, p), 0);
  EXPECT_EQ(DroppedFrames(std::numeric_limits<double>::infinity(), p), 0);
}

TEST(FrameTimingTest, RefreshIsTheMedianInterval) {
  EXPECT_FALSE(MedianSwapInterval({}));
  EXPECT_FALSE(MedianSwapInterval({1.0}));
  EXPECT_FALSE(MedianSwapInterval({1.0, 1.0}));
  // One late swap does not move the median.
  const auto m = MedianSwapInterval({0, 0.01, 0.02, 0.05, 0.06, 0.07});
  ASSERT_TRUE(m);
  EXPECT_NEAR(*m, 0.01, 1e-12);
  const auto even = MedianSwapInterval({0, 0.01, 0.03, 0.06, 0.10});
  ASSERT_TRUE(even);
  EXPECT_NEAR(*even, 0.025, 1e-12);  // intervals 0.01 0.02 0.03 0.04
  EXPECT_TRUE(PlausibleRefreshHz(59.94));
  EXPECT_TRUE(PlausibleRefreshHz(144));
  EXPECT_FALSE(PlausibleRefreshHz(5000));
  EXPECT_FALSE(PlausibleRefreshHz(std::numeric_limits<double>::quiet_NaN()));
}

TEST(DisplayTransferTest, BayerRankIsTheMatrixFromBits) {
  // The shared source computes the 4 x 4 Bayer rank from the bits of x and
  // y; it must be the matrix, at negative coordinates too.
  const int kMatrix[4][4] = {
      {0, 8, 2, 10}, {12, 4, 14, 6}, {3, 11, 1, 9}, {15, 7, 13, 5}};
  std::set<double> seen;
  for (int y = -4; y < 8; ++y) {
    for (int x = -4; x < 8; ++x) {
      const double want =
          (kMatrix[((y % 4) + 4) % 4][((x % 4) + 4) % 4] + 0.5) / 16.0;
      EXPECT_DOUBLE_EQ(BayerThreshold(x, y), want) << x << "," << y;
      seen.insert(BayerThreshold(x, y));
    }
  }
  EXPECT_EQ(seen.size(), 16u);
}

// Swap times of a display at `hz` with normal jitter of `sd_s`, from 0.
std::vector<double> Swaps(double hz, int n, double sd_s, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> jitter(0, sd_s);
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(i / hz + jitter(rng));
  return t;
}

TEST(SyncTestTest, ASteadyDisplayPasses) {
  const SyncReport r = AnalyseSwaps(Swaps(60, 25, 0.0001), 60);
  EXPECT_TRUE(r.passed) << r.Describe();
  EXPECT_TRUE(r.blocks);
  EXPECT_EQ(r.intervals, 24);
  EXPECT_EQ(r.missed, 0);
  ASSERT_TRUE(r.measured_hz && r.sd_s);
  EXPECT_NEAR(*r.measured_hz, 60, 0.1);
  EXPECT_LT(*r.sd_s, 0.0005);
  EXPECT_EQ(r.failure, "");
  EXPECT_NE(r.Describe().find("verdict: passed"), std::string::npos);
  EXPECT_NE(r.Json().find("\"passed\":true"), std::string::npos) << r.Json();
}

TEST(SyncTestTest, EachFigureFailsOnItsOwn) {
  // Swaps that return at once (Xvfb, vsync off): 1 ms apart at 60 Hz.
  SyncReport r = AnalyseSwaps(Swaps(1000, 7, 0), 60);
  EXPECT_FALSE(r.passed);
  EXPECT_FALSE(r.blocks);
  EXPECT_EQ(r.failure.rfind("swaps do not block", 0), 0u) << r.failure;
  // A display that runs at 50 Hz while it says 60: 20% off.
  r = AnalyseSwaps(Swaps(50, 25, 0.0001), 60);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(r.blocks);
  EXPECT_EQ(r.failure.rfind("the mean swap interval is ", 0), 0u) << r.failure;
  EXPECT_NE(r.failure.find("20.0% off the nominal 16.667 ms"),
            std::string::npos)
      << r.failure;
  // Jitter of 2 ms (the limit is 1 ms).
  r = AnalyseSwaps(Swaps(60, 25, 0.002, 3), 60);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.failure.find("SD"), std::string::npos) << r.failure;
  // Three missed swaps (at most 2).
  std::vector<double> t = Swaps(60, 25, 0.0001);
  for (int at : {5, 10, 15}) {
    for (size_t i = size_t(at); i < t.size(); ++i) t[i] += 1 / 60.0;
  }
  r = AnalyseSwaps(t, 60);
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.missed, 3);
  EXPECT_EQ(r.failure.rfind("3 of 24 swaps missed a refresh", 0), 0u)
      << r.failure;
  // Two are allowed; their intervals are left out of the mean and SD.
  t = Swaps(60, 27, 0.0001);
  for (int at : {5, 10}) {
    for (size_t i = size_t(at); i < t.size(); ++i) t[i] += 1 / 60.0;
  }
  r = AnalyseSwaps(t, 60);
  EXPECT_TRUE(r.passed) << r.Describe();
  EXPECT_EQ(r.valid, 24);
  EXPECT_NEAR(*r.measured_hz, 60, 0.1);
  // Too few intervals for a verdict.
  r = AnalyseSwaps(Swaps(60, 10, 0.0001), 60);
  EXPECT_FALSE(r.passed);
  EXPECT_EQ(r.failure.rfind("only 9 one-refresh swap intervals", 0), 0u)
      << r.failure;
  // Nothing to test against.
  EXPECT_FALSE(AnalyseSwaps(Swaps(60, 25, 0), 0).passed);
}

// A fake display: each frame advances the clock by `step` seconds.
struct FakeDisplay {
  double step;
  double now = 0;
  int frames = 0;
  double Show() {
    ++frames;
    now += step;
    return now;
  }
};

TEST(SyncTestTest, NonBlockingSwapsAreCaughtAtOnce) {
  FakeDisplay fast{0.0005};
  std::vector<double> times;
  const SyncReport r =
      RunSyncTest([&] { return fast.Show(); }, 60, SyncThresholds{}, &times);
  EXPECT_FALSE(r.blocks);
  // The warm-up swaps and early_intervals + 1 timed swaps, no more.
  const SyncThresholds th;
  EXPECT_EQ(fast.frames, th.warmup_swaps + th.early_intervals + 1);
  EXPECT_EQ(times.size(), size_t(th.early_intervals + 1));
  // A display that cannot keep up stops after its third missed swap.
  FakeDisplay slow{0.1};
  const SyncReport s = RunSyncTest([&] { return slow.Show(); }, 60);
  EXPECT_FALSE(s.passed);
  EXPECT_EQ(slow.frames, th.warmup_swaps + th.max_missed + 2);
}

TEST(SyncTestTest, ARealDisplayIsSampledUnderHalfASecond) {
  for (double hz : {50.0, 60.0, 75.0, 85.0, 100.0, 120.0, 144.0, 240.0}) {
    FakeDisplay d{1 / hz};
    const SyncReport r = RunSyncTest([&] { return d.Show(); }, hz);
    EXPECT_TRUE(r.passed) << hz << " Hz\n" << r.Describe();
    EXPECT_LE(d.now, 0.5) << hz << " Hz: " << d.frames << " frames";
  }
}

TEST(MarkerTest, LevelsEncodeContentAndTrial) {
  using protocols::FrameContent;
  std::set<int> levels;
  for (FrameContent c : protocols::FrameContents()) {
    for (int trial : {0, 1, 7, 15, 16, 33}) {
      const int level = MarkerLevel(c, trial);
      ASSERT_GE(level, 0);
      ASSERT_LE(level, 255);
      // A photodiode thresholded at 150 sees exactly the stimulus frames.
      EXPECT_EQ(level >= 150, protocols::ShowsStimulus(c))
          << protocols::FrameContentName(c);
      const auto decoded = DecodeMarker(level);
      ASSERT_TRUE(decoded.has_value());
      EXPECT_EQ(decoded->first, c);
      EXPECT_EQ(decoded->second, trial % 16);
      if (trial < 16) levels.insert(level);
    }
  }
  EXPECT_EQ(levels.size(), protocols::FrameContents().size() * 4);
  EXPECT_FALSE(DecodeMarker(150).has_value());  // between bands
  EXPECT_FALSE(DecodeMarker(-1).has_value());
}

TEST(KeyNamesTest, EveryProtocolKeyHasADistinctGlfwKey) {
  std::set<int> codes;
  for (const std::string& name : protocols::KeyNames()) {
    const auto code = GlfwKeyForName(name);
    ASSERT_TRUE(code) << name;
    codes.insert(*code);
  }
  EXPECT_EQ(codes.size(), protocols::KeyNames().size());
  EXPECT_FALSE(GlfwKeyForName("F13"));
  EXPECT_FALSE(GlfwKeyForName(""));
  EXPECT_FALSE(GlfwKeyForName("kp_x"));
}

TEST(SimulatedObserverIndexTest, SimNIsN) {
  EXPECT_EQ(SimulatedObserverIndex("sim01"), 1);
  EXPECT_EQ(SimulatedObserverIndex("sim12"), 12);
  EXPECT_EQ(SimulatedObserverIndex("p07"), 1);
  EXPECT_EQ(SimulatedObserverIndex("sim"), 1);
  EXPECT_EQ(SimulatedObserverIndex("sim00"), 1);
  EXPECT_EQ(SimulatedObserverIndex("simx"), 1);
  EXPECT_EQ(SimulatedObserverIndex("sim99999999999999"), 1);
}

}  // namespace
}  // namespace relief::app
