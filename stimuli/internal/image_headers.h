// Image headers read by Relief itself: binary PGM/PPM, and the declared
// sizes of GIF, WebP, JPEG 2000 and OpenEXR files, whose readers in the
// image module would otherwise allocate from a hostile header (or decode the
// whole image) before Relief can refuse it.
#ifndef RELIEF_STIMULI_INTERNAL_IMAGE_HEADERS_H_
#define RELIEF_STIMULI_INTERNAL_IMAGE_HEADERS_H_

#include <cstdint>
#include <string>
#include <string_view>

namespace relief::stimuli::internal {

/// "P5" or "P6" followed by white space or a comment.
bool IsBinaryPnm(std::string_view head);

struct PnmHeader {
  bool ok = false;
  std::string error;
  int width = 0;
  int height = 0;
  int channels = 0;  // 1 (P5) or 3 (P6)
  int maxval = 0;    // 1 to 65535
  size_t data_offset = 0;
};

/// Parses the header at the start of `head` (the file's first bytes):
/// magic, width, height and maxval, each after white space and `#`
/// comments, then one white-space byte.
PnmHeader ParsePnmHeader(std::string_view head);

/// What a GIF, WebP, JPEG 2000, DPX or OpenEXR header declares.
struct DeclaredSize {
  bool known = false;  // false: not a format checked here
  int width = 0;
  int height = 0;
  int channels = 0;
  int bytes_per_sample = 1;  // as decoded: 1 (GIF, WebP), 2 (JPEG 2000
                             // up to 16 bits), 4 (EXR, as float)
  std::string codec;         // "gif", "webp", "jpeg2000", "dpx", "openexr"
  std::string error;         // why the header is refused
};

/// Reads the header of a GIF, WebP, JPEG 2000, DPX or OpenEXR file (`magic` =
/// its first bytes,
/// `fd` open for reading, `file_size` its size) into `declared`. For
/// OpenEXR also checks that every chunk the offset table names lies inside
/// the file with its declared data size; for JPEG (declared->known stays
/// false) that the Photoshop/IPTC metadata of its APP13 segments lies
/// inside them; for TIFF that RowsPerStrip does not ask for a strip far
/// beyond the image. Returns false (and the reason in
/// declared->error) for a header that cannot be right; true otherwise
/// (declared->known false for other formats).
bool PrecheckHeader(int fd, int64_t file_size, std::string_view magic,
                    DeclaredSize* declared);

}  // namespace relief::stimuli::internal

#endif  // RELIEF_STIMULI_INTERNAL_IMAGE_HEADERS_H_
