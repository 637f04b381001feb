#include "relief/protocols/stimulus_spec.h"

#include <gtest/gtest.h>

#include "protocols/internal/sha256.h"

namespace relief::protocols {
namespace {

using stimuli::Fiducial;
using stimuli::Mode;
using stimuli::ModeName;
using stimuli::ParseMode;
using stimuli::Profile;

TEST(Sha256Test, KnownVectors) {
  // FIPS 180-2 examples, and a message that needs two padding blocks.
  EXPECT_EQ(internal::Sha256Hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(internal::Sha256Hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(internal::Sha256Hex(
                "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(internal::Sha256Hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

StimulusSpec Example() {
  StimulusSpec s;
  s.mode = Mode::k25D;
  s.texture = "builtin:plaster";
  s.object = "cylinder";
  s.s = 0.09;
  s.theta_deg = 40;
  s.phi_deg = 0;
  s.offset_x = 12;
  s.offset_y = 7;
  return s;
}

TEST(StimulusSpecTest, CanonicalTextIsFixed) {
  EXPECT_EQ(Example().CanonicalText(),
            "mode=2.5d\ntexture=builtin:plaster\ntexture_scale=1\n"
            "object=cylinder\ns=0.09\nfiducial=median\nprofile=paper\n"
            "theta_deg=40\nphi_deg=0\nwidth_px=512\nheight_px=512\n"
            "offset_x=12\noffset_y=7\nbackground=0.5\n");
  // The hash is a function of that text alone: a golden value guards it.
  EXPECT_EQ(Example().ContentHash(),
            internal::Sha256Hex(Example().CanonicalText()).substr(0, 16));
  EXPECT_EQ(Example().ContentHash().size(), 16u);
}

TEST(StimulusSpecTest, EveryFieldThatChangesTheImageChangesTheHash) {
  const std::string base = Example().ContentHash();
  std::vector<StimulusSpec> variants(12, Example());
  variants[0].s = 0.1;
  variants[1].theta_deg = 41;
  variants[2].phi_deg = 90;
  variants[3].object = "sphere";
  variants[4].texture = "builtin:gaussian";
  variants[5].width_px = 256;
  variants[6].offset_x = 13;
  variants[7].offset_y = 8;
  variants[8].fiducial = {Fiducial::Kind::kValue, 0.4};
  variants[9].profile = Profile::kSmooth;
  variants[10].background = 0.2;
  variants[11].texture_scale = 2;
  for (size_t i = 0; i < variants.size(); ++i) {
    EXPECT_NE(variants[i].ContentHash(), base) << i;
  }
}

TEST(StimulusSpecTest, FieldsAModeIgnoresDoNotChangeTheHash) {
  StimulusSpec a = Example();
  a.mode = Mode::kDiffuse;
  StimulusSpec b = a;
  b.s = 0.5;  // diffuse ignores s
  b.fiducial.kind = Fiducial::Kind::kMean;
  b.roughness = 0.9;                   // and the blackshot roughness
  b.texture_file = "/somewhere/else";  // and where the file lives
  EXPECT_EQ(a.ContentHash(), b.ContentHash());
  StimulusSpec w = Example();
  w.mode = Mode::kWarp;
  StimulusSpec w2 = w;
  w2.theta_deg = 70;  // warp is unlit
  EXPECT_EQ(w.ContentHash(), w2.ContentHash());
  StimulusSpec k = Example();
  k.mode = Mode::kBlackshot;
  StimulusSpec k2 = k;
  k2.roughness = 0.5;
  EXPECT_NE(k.ContentHash(), k2.ContentHash());
  StimulusSpec p = Example();
  p.mode = Mode::kPhysical;
  p.surface_preset = "high";
  StimulusSpec p2 = p;
  p2.texture = "builtin:gaussian";  // the physical surface has no texture
  EXPECT_EQ(p.ContentHash(), p2.ContentHash());
  p2.surface_seed = 2;
  EXPECT_NE(p.ContentHash(), p2.ContentHash());
}

TEST(StimulusSpecTest, ModeNamesRoundTrip) {
  for (Mode m : {Mode::kWarp, Mode::kDiffuse, Mode::kBlackshot, Mode::k25D,
                 Mode::kPhysical}) {
    EXPECT_EQ(ParseMode(ModeName(m)), m);
  }
  EXPECT_FALSE(ParseMode("2.5D").has_value());
}

}  // namespace
}  // namespace relief::protocols
