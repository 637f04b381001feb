// The display transfer of relief run, written once in the common subset of
// GLSL 3.30 and C++: how a rendered gray value, read as linear luminance
// relative to the display's range (0 = its lowest, 1 = its highest), becomes
// the 8-bit value a pixel shows (docs/GL.md, "The display transfer").
//
// The C++ side (relief/stimuli/display_formula.h) includes this file inside
// a class, in double precision: relief run's DisplayTransfer
// (app/presentation.h) and the encodings of image files for a display
// (relief/stimuli/image_encoding.h) evaluate it there. The runner's fragment
// shader (app/display_program.cc) gets it embedded at build time, in float,
// with the parameters as a uniform. The macros:
//   RELIEF_FLOAT    double in C++, float in GLSL
//   RELIEF_STORAGE  empty in C++ (a member), `uniform` in GLSL
//   RELIEF_CONST    `const` in C++ (the functions are const members), empty
//                   in GLSL
// and ReliefRound(x) is round-half-away-from-zero for x >= 0 in both.

// The parameters, as DisplayTransfer (app/presentation.h) sets them.
struct ReliefTransferParams {
  int kind;                   // 0 identity, 1 gamma, 2 calibration table
  RELIEF_FLOAT gamma;         // kind 1: drive = linear^(1 / gamma)
  int table_n;                // kind 2: points, 2..256
  RELIEF_FLOAT table_d[256];  // kind 2: digital values 0..255, increasing
  RELIEF_FLOAT table_l[256];  // kind 2: luminances (cd/m2), increasing
  int dither_bits;            // 0: off; 9..16: ordered dithering
};
RELIEF_STORAGE ReliefTransferParams relief_transfer;

// The drive value in [0, 1] for `linear` (clamped to [0, 1]; NaN gives 0):
// linear^(1/gamma), or the calibration table's inverse (piecewise linear)
// at the luminance lo + linear (hi - lo). Not yet quantised.
RELIEF_FLOAT ReliefDisplayMap(RELIEF_FLOAT linear) RELIEF_CONST {
  if (!(linear >= 0.0)) return 0.0;
  linear = min(linear, 1.0);
  if (relief_transfer.kind == 1) return pow(linear, 1.0 / relief_transfer.gamma);
  if (relief_transfer.kind == 2) {
    RELIEF_FLOAT lo = relief_transfer.table_l[0];
    RELIEF_FLOAT hi = relief_transfer.table_l[relief_transfer.table_n - 1];
    RELIEF_FLOAT want = lo + linear * (hi - lo);
    int i = 1;
    while (i + 1 < relief_transfer.table_n &&
           relief_transfer.table_l[i] < want) {
      ++i;
    }
    RELIEF_FLOAT l0 = relief_transfer.table_l[i - 1];
    RELIEF_FLOAT l1 = relief_transfer.table_l[i];
    RELIEF_FLOAT d0 = relief_transfer.table_d[i - 1];
    RELIEF_FLOAT d1 = relief_transfer.table_d[i];
    RELIEF_FLOAT f = clamp((want - l0) / (l1 - l0), 0.0, 1.0);
    return (d0 + f * (d1 - d0)) / 255.0;
  }
  return linear;
}

// The forward transfer, ReliefDisplayMap's inverse: what drive value `drive`
// (clamped to [0, 1]; NaN gives 0) shows. For a calibration table, the
// luminance in cd/m2, interpolated linearly between the table's points;
// otherwise the relative luminance drive^gamma (or drive).
RELIEF_FLOAT ReliefDisplayLuminance(RELIEF_FLOAT drive) RELIEF_CONST {
  if (!(drive >= 0.0)) drive = 0.0;
  drive = min(drive, 1.0);
  if (relief_transfer.kind == 1) return pow(drive, relief_transfer.gamma);
  if (relief_transfer.kind == 2) {
    RELIEF_FLOAT d = drive * 255.0;
    int i = 1;
    while (i + 1 < relief_transfer.table_n && relief_transfer.table_d[i] < d) {
      ++i;
    }
    RELIEF_FLOAT d0 = relief_transfer.table_d[i - 1];
    RELIEF_FLOAT d1 = relief_transfer.table_d[i];
    RELIEF_FLOAT l0 = relief_transfer.table_l[i - 1];
    RELIEF_FLOAT l1 = relief_transfer.table_l[i];
    RELIEF_FLOAT f = clamp((d - d0) / (d1 - d0), 0.0, 1.0);
    return l0 + f * (l1 - l0);
  }
  return drive;
}

// The rank 0..15 of pixel (x, y) in the 4 x 4 Bayer matrix
//   0  8  2 10
//  12  4 14  6
//   3 11  1  9
//  15  7 13  5
// (row y mod 4, column x mod 4), by interleaving the bits of x ^ y and y.
int ReliefBayerRank(int x, int y) RELIEF_CONST {
  int a = (x ^ y) & 3;
  int b = y & 3;
  return ((a & 1) << 3) | ((b & 1) << 2) | (a & 2) | ((b & 2) >> 1);
}

// The ordered-dither threshold in (0, 1) at pixel (x, y).
RELIEF_FLOAT ReliefBayerThreshold(int x, int y) RELIEF_CONST {
  return (RELIEF_FLOAT(ReliefBayerRank(x, y)) + 0.5) / 16.0;
}

// The 8-bit level (a whole number in [0, 255]) that pixel (x, y) shows for
// `drive` (ReliefDisplayMap's result, clamped to [0, 1]). Without
// dithering round(255 drive); with it, drive rounded to dither_bits bits,
// then to 8 bits down or up by the Bayer threshold, so that a 4 x 4 block
// averages to the finer value.
RELIEF_FLOAT ReliefDisplayQuantize(RELIEF_FLOAT drive, int x,
                                   int y) RELIEF_CONST {
  if (!(drive >= 0.0)) drive = 0.0;
  drive = min(drive, 1.0);
  if (relief_transfer.dither_bits == 0) return ReliefRound(drive * 255.0);
  RELIEF_FLOAT levels = RELIEF_FLOAT((1 << relief_transfer.dither_bits) - 1);
  RELIEF_FLOAT fine = ReliefRound(drive * levels) / levels;
  return clamp(floor(fine * 255.0 + ReliefBayerThreshold(x, y)), 0.0, 255.0);
}
