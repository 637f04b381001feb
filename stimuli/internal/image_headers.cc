#include "image_headers.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

namespace relief::stimuli::internal {

namespace {

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' ||
         c == '\v';
}

}  // namespace

bool IsBinaryPnm(std::string_view head) {
  return head.size() >= 3 && head[0] == 'P' &&
         (head[1] == '5' || head[1] == '6') &&
         (IsSpace(head[2]) || head[2] == '#');
}

PnmHeader ParsePnmHeader(std::string_view head) {
  PnmHeader h;
  size_t at = 2;
  // White space, then `#` comments to the end of their line, repeatedly.
  auto skip = [&] {
    while (true) {
      while (at < head.size() && IsSpace(head[at])) ++at;
      if (at < head.size() && head[at] == '#') {
        while (at < head.size() && head[at] != '\n') ++at;
        continue;
      }
      return;
    }
  };
  auto number = [&](int* out) {
    skip();
    const size_t start = at;
    long long v = 0;
    while (at < head.size() && head[at] >= '0' && head[at] <= '9' &&
           at - start < 12) {
      v = v * 10 + (head[at] - '0');
      ++at;
    }
    if (at == start || at - start >= 12) return false;
    *out = static_cast<int>(std::min<long long>(v, 1LL << 30));
    return true;
  };
  h.channels = head[1] == '5' ? 1 : 3;
  if (!number(&h.width) || !number(&h.height) || !number(&h.maxval)) {
    h.error = "not a valid PGM/PPM header";
    return h;
  }
  if (at >= head.size() || !IsSpace(head[at])) {
    h.error = "not a valid PGM/PPM header";
    return h;
  }
  if (h.maxval < 1 || h.maxval > 65535) {
    h.error =
        "PGM/PPM maxval " + std::to_string(h.maxval) + " is not in [1, 65535]";
    return h;
  }
  h.data_offset = at + 1;
  h.ok = true;
  return h;
}

namespace {

// A bounded little-endian reader over a buffer.
class Cursor {
 public:
  Cursor(const std::vector<char>& data, size_t at) : data_(data), at_(at) {}
  bool ok() const { return ok_; }
  size_t at() const { return at_; }
  void Skip(size_t n) {
    if (!ok_ || n > data_.size() - at_) {
      ok_ = false;
      return;
    }
    at_ += n;
  }
  int32_t I32() { return static_cast<int32_t>(U32()); }
  uint32_t U32() {
    uint32_t v = 0;
    if (!ok_ || data_.size() - at_ < 4) {
      ok_ = false;
      return 0;
    }
    for (int i = 3; i >= 0; --i) {
      v = (v << 8) | static_cast<unsigned char>(data_[at_ + i]);
    }
    at_ += 4;
    return v;
  }
  uint8_t U8() {
    if (!ok_ || at_ >= data_.size()) {
      ok_ = false;
      return 0;
    }
    return static_cast<uint8_t>(data_[at_++]);
  }
  // A NUL-terminated string of at most `max` characters.
  std::string Name(size_t max) {
    std::string s;
    while (ok_) {
      if (at_ >= data_.size()) {
        ok_ = false;
        break;
      }
      const char c = data_[at_++];
      if (c == '\0') break;
      if (s.size() >= max) {
        ok_ = false;
        break;
      }
      s += c;
    }
    return s;
  }

 private:
  const std::vector<char>& data_;
  size_t at_;
  bool ok_ = true;
};

bool ReadAt(int fd, int64_t offset, void* out, size_t n) {
  size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, static_cast<char*>(out) + done, n - done,
                              static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    done += static_cast<size_t>(r);
  }
  return true;
}

uint64_t LittleEndian64(const unsigned char* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

struct ExrPart {
  bool has_window = false;
  int64_t xmin = 0, ymin = 0, xmax = -1, ymax = -1;
  int channels = 0;
  int compression = 0;
  bool tiled = false;
  bool deep = false;
  uint32_t tile_x = 0, tile_y = 0;
  int level_mode = 0, rounding = 0;
  int64_t chunk_count = -1;  // the chunkCount attribute (multi-part files)
};

int LinesPerChunk(int compression) {
  switch (compression) {
    case 3:  // ZIP
    case 5:  // PXR24
      return 16;
    case 4:  // PIZ
    case 6:  // B44
    case 7:  // B44A
    case 8:  // DWAA
      return 32;
    case 9:  // DWAB
      return 256;
    default:  // NONE, RLE, ZIPS
      return 1;
  }
}

int64_t LevelCount(int64_t size, int rounding) {
  int64_t levels = 1;
  // floor(log2(size)) or ceil(log2(size)), plus one.
  int64_t s = size;
  int lg = 0;
  while (s > 1) {
    s >>= 1;
    ++lg;
  }
  if (rounding == 1 && (int64_t{1} << lg) < size) ++lg;
  levels += lg;
  return levels;
}

int64_t LevelSize(int64_t size, int64_t level, int rounding) {
  const int64_t d = int64_t{1} << std::min<int64_t>(level, 62);
  int64_t s = rounding == 1 ? (size + d - 1) / d : size / d;
  return std::max<int64_t>(s, 1);
}

// The number of chunks (offset table entries) of a part; -1 if absurd.
int64_t ChunkCount(const ExrPart& p) {
  const int64_t w = p.xmax - p.xmin + 1, h = p.ymax - p.ymin + 1;
  if (!p.tiled) {
    const int64_t lines = LinesPerChunk(p.compression);
    return (h + lines - 1) / lines;
  }
  if (p.tile_x == 0 || p.tile_y == 0) return -1;
  auto tiles = [&](int64_t lw, int64_t lh) {
    return ((lw + p.tile_x - 1) / p.tile_x) * ((lh + p.tile_y - 1) / p.tile_y);
  };
  int64_t total = 0;
  if (p.level_mode == 0) return tiles(w, h);
  if (p.level_mode == 1) {
    const int64_t levels = LevelCount(std::max(w, h), p.rounding);
    for (int64_t l = 0; l < levels; ++l) {
      total += tiles(LevelSize(w, l, p.rounding), LevelSize(h, l, p.rounding));
      if (total > (int64_t{1} << 40)) return -1;
    }
    return total;
  }
  if (p.level_mode == 2) {
    const int64_t lx = LevelCount(w, p.rounding),
                  ly = LevelCount(h, p.rounding);
    for (int64_t j = 0; j < ly; ++j) {
      for (int64_t i = 0; i < lx; ++i) {
        total +=
            tiles(LevelSize(w, i, p.rounding), LevelSize(h, j, p.rounding));
        if (total > (int64_t{1} << 40)) return -1;
      }
    }
    return total;
  }
  return -1;
}

// One attribute of an OpenEXR header, `size` bytes at `value` of `head`,
// into `part` where it is one the checks need.
void ReadExrAttribute(const std::vector<char>& head, size_t max_name,
                      const std::string& name, const std::string& type,
                      int32_t size, size_t value, ExrPart* part) {
  Cursor v(head, value);
  if (name == "dataWindow" && type == "box2i" && size == 16) {
    part->xmin = v.I32();
    part->ymin = v.I32();
    part->xmax = v.I32();
    part->ymax = v.I32();
    part->has_window = true;
  } else if (name == "channels" && type == "chlist") {
    while (v.at() < value + size_t(size)) {
      const std::string channel = v.Name(max_name);
      if (!v.ok()) break;
      if (channel.empty()) break;
      v.Skip(16);  // type, pLinear + reserved, x and y sampling
      ++part->channels;
    }
  } else if (name == "compression" && size >= 1) {
    part->compression = v.U8();
  } else if (name == "tiles" && type == "tiledesc" && size >= 9) {
    part->tile_x = v.U32();
    part->tile_y = v.U32();
    const uint8_t mode = v.U8();
    part->level_mode = mode & 0x0f;
    part->rounding = (mode >> 4) & 0x0f;
  } else if (name == "type" && type == "string") {
    const std::string t(head.data() + value, size_t(size));
    part->tiled = t == "tiledimage";
    part->deep = t == "deepscanline" || t == "deeptile";
  } else if (name == "chunkCount" && type == "int" && size == 4) {
    part->chunk_count = v.I32();
  }
}

// The headers of an OpenEXR file (one, or a multi-part file's list), read
// with `c` from `head`, to *parts; false with *why where they are corrupt.
bool ReadExrHeaders(const std::vector<char>& head, uint32_t version, Cursor* c,
                    std::vector<ExrPart>* parts, std::string* why) {
  const bool single_tiled = version & 0x200;
  const size_t max_name = (version & 0x400) ? 255 : 31;
  const bool multipart = version & 0x1000;
  while (true) {
    ExrPart part;
    part.tiled = single_tiled;
    bool any = false;
    while (true) {
      const std::string name = c->Name(max_name);
      if (!c->ok()) {
        *why = "has a truncated or corrupt header";
        return false;
      }
      if (name.empty()) break;
      any = true;
      const std::string type = c->Name(max_name);
      const int32_t size = c->I32();
      if (!c->ok() || size < 0 || size_t(size) > head.size() - c->at()) {
        *why = "has a truncated or corrupt header";
        return false;
      }
      ReadExrAttribute(head, max_name, name, type, size, c->at(), &part);
      c->Skip(size_t(size));
    }
    if (!any) {
      if (parts->empty()) {
        *why = "has no header";
        return false;
      }
      break;  // the empty header that ends a multi-part file's list
    }
    parts->push_back(part);
    if (!multipart) break;
  }
  if (!c->ok()) {
    *why = "has a truncated or corrupt header";
    return false;
  }
  return true;
}

// The offset tables, one per part from `table` on; every chunk of the first
// part must lie inside the file with the data size its own header declares.
bool CheckExrChunks(int fd, int64_t file_size, int64_t table,
                    const std::vector<ExrPart>& parts, bool multipart,
                    std::string* why) {
  for (size_t k = 0; k < parts.size(); ++k) {
    const ExrPart& p = parts[k];
    const int64_t count = p.chunk_count >= 0 ? p.chunk_count : ChunkCount(p);
    if (count < 0 || count > (file_size - table) / 8) {
      *why = "is truncated or corrupt (its chunk table does not fit)";
      return false;
    }
    if (k == 0) {
      std::vector<unsigned char> offsets(static_cast<size_t>(count) * 8);
      if (!ReadAt(fd, table, offsets.data(), offsets.size())) {
        *why = "cannot be read";
        return false;
      }
      const int64_t data_start = table + 8 * count;
      const size_t chunk_header = (multipart ? 4 : 0) + (p.tiled ? 16 : 4) + 4;
      for (int64_t i = 0; i < count; ++i) {
        const uint64_t offset = LittleEndian64(&offsets[size_t(i) * 8]);
        if (offset < uint64_t(data_start) ||
            offset > uint64_t(file_size) - chunk_header) {
          *why = "is truncated or corrupt (chunk " + std::to_string(i) +
                 " lies outside the file)";
          return false;
        }
        unsigned char header[28];
        if (!ReadAt(fd, int64_t(offset), header, chunk_header)) {
          *why = "cannot be read";
          return false;
        }
        const unsigned char* s = header + chunk_header - 4;
        const int32_t size =
            int32_t(uint32_t(s[0]) | uint32_t(s[1]) << 8 |
                    uint32_t(s[2]) << 16 | uint32_t(s[3]) << 24);
        if (size < 0 ||
            int64_t(offset) + int64_t(chunk_header) + size > file_size) {
          *why = "is truncated or corrupt (chunk " + std::to_string(i) +
                 " declares " + std::to_string(size) +
                 " bytes past the end of the file)";
          return false;
        }
      }
    }
    table += 8 * count;
  }
  return true;
}

bool PrecheckExr(int fd, int64_t file_size, DeclaredSize* d) {
  auto refuse = [d](const std::string& why) {
    d->error = "OpenEXR file " + why;
    return false;
  };
  // The headers: read as much as they need, up to 16 MiB.
  const size_t cap =
      static_cast<size_t>(std::min<int64_t>(file_size, int64_t{16} << 20));
  std::vector<char> head(cap);
  if (!ReadAt(fd, 0, head.data(), cap)) return refuse("cannot be read");
  Cursor c(head, 4);
  const uint32_t version = c.U32();
  if ((version & 0xff) != 2) return refuse("of an unknown version");
  const bool deep = version & 0x800;
  const bool multipart = version & 0x1000;
  if (deep && !multipart) return refuse("holds deep data, not supported");
  std::vector<ExrPart> parts;
  std::string why;
  if (!ReadExrHeaders(head, version, &c, &parts, &why)) return refuse(why);
  const ExrPart& first = parts.front();
  if (!first.has_window) return refuse("has no data window");
  if (first.deep) return refuse("holds deep data, not supported");
  const int64_t w = first.xmax - first.xmin + 1;
  const int64_t h = first.ymax - first.ymin + 1;
  d->known = true;
  d->codec = "openexr";
  d->width = static_cast<int>(std::clamp<int64_t>(w, 0, INT32_MAX));
  d->height = static_cast<int>(std::clamp<int64_t>(h, 0, INT32_MAX));
  d->channels = first.channels;
  d->bytes_per_sample = 4;
  if (w <= 0 || h <= 0 || w > INT32_MAX || h > INT32_MAX) return true;
  if (!CheckExrChunks(fd, file_size, static_cast<int64_t>(c.at()), parts,
                      multipart, &why)) {
    return refuse(why);
  }
  return true;
}

// The IPTC block of a JPEG's Photoshop APP13 segment (`p`, its payload
// after the length): every Photoshop resource, and every IPTC record of the
// IPTC resource, must lie inside the segment. The image library's IPTC
// reader trusts these lengths and reads past the segment when they lie
// (found by tests/fuzz/image_fuzzer); it also reads the first resource at
// fixed offsets, which agree with the format only when its name is empty.
bool CheckPhotoshopSegment(const std::vector<unsigned char>& p,
                           std::string* why) {
  static constexpr char kTag[] = "Photoshop 3.0";  // and a NUL
  if (p.size() < sizeof(kTag) ||
      std::memcmp(p.data(), kTag, sizeof(kTag)) != 0) {
    return true;  // not Photoshop metadata: the library does not read it
  }
  auto be16 = [&](size_t at) { return size_t(p[at]) << 8 | p[at + 1]; };
  size_t at = sizeof(kTag);
  bool first = true;
  while (at + 4 <= p.size() && std::memcmp(&p[at], "8BIM", 4) == 0) {
    if (at + 7 > p.size()) break;
    const size_t id = be16(at + 4);
    const size_t name = 1 + p[at + 6] + ((1 + p[at + 6]) % 2);  // even
    if (at + 6 + name + 4 > p.size()) {
      *why = "its Photoshop metadata runs past its segment";
      return false;
    }
    if (first && id == 0x0404 && name != 2) {
      *why = "its IPTC metadata has a resource name the reader misreads";
      return false;
    }
    const size_t size_at = at + 6 + name;
    const uint64_t size = uint64_t(be16(size_at)) << 16 | be16(size_at + 2);
    const size_t data = size_at + 4;
    if (size > p.size() - data) {
      *why = "its Photoshop metadata runs past its segment";
      return false;
    }
    if (id == 0x0404) {
      // IPTC records: 0x1C, record, dataset, a 16-bit length (the high bit
      // marks an extended length, which a 64 KiB segment never needs).
      size_t r = data;
      const size_t end = data + size;
      while (r < end && p[r] == 0x1c) {
        if (end - r < 5) {
          *why = "its IPTC metadata ends inside a record";
          return false;
        }
        const size_t len = be16(r + 3);
        if ((len & 0x8000) != 0 || len > end - r - 5) {
          *why = "an IPTC record of its metadata runs past its block";
          return false;
        }
        r += 5 + len;
      }
    }
    at = data + size + size % 2;
    first = false;
  }
  return true;
}

// JPEG: every APP13 segment the decoder may keep. The decoder skips bytes
// it does not expect until the next marker and, for a progressive file,
// reads markers between the scans as well, so every FF ED in the file is
// taken as one (inside compressed data an FF is always followed by 00 or
// a restart marker; inside another segment the check is merely strict).
bool CheckJpegMetadata(int fd, int64_t file_size, std::string* why) {
  constexpr int64_t kChunk = 1 << 20;
  std::vector<unsigned char> chunk;
  for (int64_t base = 0; base + 1 < file_size; base += kChunk) {
    // One byte more than the chunk, so that a marker across two is seen.
    chunk.resize(size_t(std::min<int64_t>(kChunk + 1, file_size - base)));
    if (!ReadAt(fd, base, chunk.data(), chunk.size())) return true;
    for (size_t k = 0; k + 1 < chunk.size(); ++k) {
      if (chunk[k] != 0xff || chunk[k + 1] != 0xed) continue;
      const int64_t at = base + int64_t(k);
      unsigned char h[2];
      if (at + 4 > file_size || !ReadAt(fd, at + 2, h, 2)) continue;
      const int64_t len = int64_t(h[0]) << 8 | h[1];
      if (len < 2) continue;
      std::vector<unsigned char> payload(
          size_t(std::min<int64_t>(len - 2, file_size - at - 4)));
      if (!ReadAt(fd, at + 4, payload.data(), payload.size())) continue;
      if (!CheckPhotoshopSegment(payload, why)) return false;
    }
  }
  return true;
}

// TIFF (classic, either byte order): a RowsPerStrip far beyond the image's
// rows makes the image library allocate a strip buffer of that many rows
// before it reads anything (2.7 GB for a 5 x 3 image; found by
// tests/fuzz/image_fuzzer). The format's default, 2^32 - 1 ("one strip"),
// is clamped by the library and passes.
bool CheckTiffStrips(int fd, int64_t file_size, std::string* why) {
  unsigned char h[8];
  if (file_size < 8 || !ReadAt(fd, 0, h, 8)) return true;
  const bool le = h[0] == 'I';
  auto u16 = [le](const unsigned char* b) {
    return le ? uint32_t(b[0]) | uint32_t(b[1]) << 8
              : uint32_t(b[0]) << 8 | uint32_t(b[1]);
  };
  auto u32 = [le](const unsigned char* b) {
    return le ? uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 |
                    uint32_t(b[3]) << 24
              : uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 |
                    uint32_t(b[2]) << 8 | uint32_t(b[3]);
  };
  if (u16(h + 2) != 42) return true;  // BigTIFF or not TIFF: not checked
  const int64_t ifd = u32(h + 4);
  unsigned char c[2];
  if (ifd + 2 > file_size || !ReadAt(fd, ifd, c, 2)) return true;
  const int64_t count = std::min<int64_t>(u16(c), (file_size - ifd - 2) / 12);
  std::vector<unsigned char> e(size_t(count) * 12);
  if (!ReadAt(fd, ifd + 2, e.data(), e.size())) return true;
  uint64_t width = 0, height = 0, spp = 1, bps = 1, rps = 0xffffffffu;
  for (int64_t i = 0; i < count; ++i) {
    const unsigned char* x = &e[size_t(i) * 12];
    const uint32_t tag = u16(x), type = u16(x + 2), n = u32(x + 4);
    // One SHORT or LONG (SLONG too) stored in the entry itself; for the
    // bits per sample of several channels, the first of the array.
    uint64_t v = 0;
    if (type == 3 && n <= 2) {
      v = u16(x + 8);
    } else if ((type == 4 || type == 9) && n == 1) {
      v = u32(x + 8);
    } else if (type == 3 && tag == 258) {
      unsigned char b[2];
      if (!ReadAt(fd, u32(x + 8), b, 2)) continue;
      v = u16(b);
    } else {
      continue;
    }
    if (tag == 256) width = v;
    if (tag == 257) height = v;
    if (tag == 258) bps = v;
    if (tag == 277) spp = v;
    if (tag == 278) rps = v;
  }
  if (rps == 0xffffffffu || rps <= height) return true;
  const uint64_t strip = rps * width * spp * ((bps + 7) / 8);
  if (strip <= (uint64_t{64} << 20)) return true;
  *why = "TIFF file: RowsPerStrip " + std::to_string(rps) +
         " for an image of " + std::to_string(height) +
         " rows (a strip buffer of " + std::to_string(strip >> 20) +
         " MB before any pixel is read)";
  return false;
}

// WebP: its reader decodes the whole image on open; the size from the
// VP8L, VP8X or key-frame header.
bool PrecheckWebp(int fd, int64_t file_size, DeclaredSize* declared) {
  unsigned char h[32] = {0};
  if (!ReadAt(fd, 0, h, size_t(std::min<int64_t>(file_size, 32)))) {
    declared->error = "WebP file cannot be read";
    return false;
  }
  declared->known = true;
  declared->codec = "webp";
  declared->channels = 4;
  declared->bytes_per_sample = 1;
  if (std::memcmp(h + 12, "VP8L", 4) == 0) {
    const uint32_t bits = uint32_t(h[21]) | uint32_t(h[22]) << 8 |
                          uint32_t(h[23]) << 16 | uint32_t(h[24]) << 24;
    declared->width = int(bits & 0x3fff) + 1;
    declared->height = int((bits >> 14) & 0x3fff) + 1;
  } else if (std::memcmp(h + 12, "VP8X", 4) == 0) {
    declared->width = int(h[24] | (h[25] << 8) | (h[26] << 16)) + 1;
    declared->height = int(h[27] | (h[28] << 8) | (h[29] << 16)) + 1;
  } else {  // "VP8 ": the key frame's 14-bit sizes
    declared->width = (h[26] | (h[27] << 8)) & 0x3fff;
    declared->height = (h[28] | (h[29] << 8)) & 0x3fff;
  }
  return true;
}

// JPEG 2000 (a codestream, `j2k`, or a JP2 file): its reader decodes the
// whole image on open. The SIZ marker or the ihdr box, in the first KiB.
bool PrecheckJpeg2000(int fd, int64_t file_size, bool j2k, bool jp2,
                      DeclaredSize* declared) {
  std::vector<char> head(size_t(std::min<int64_t>(file_size, 1024)));
  if (!ReadAt(fd, 0, head.data(), head.size())) {
    declared->error = "JPEG 2000 file cannot be read";
    return false;
  }
  auto be32 = [&](size_t at) {
    return uint32_t(uint8_t(head[at])) << 24 |
           uint32_t(uint8_t(head[at + 1])) << 16 |
           uint32_t(uint8_t(head[at + 2])) << 8 |
           uint32_t(uint8_t(head[at + 3]));
  };
  auto be16 = [&](size_t at) {
    return int(uint8_t(head[at])) << 8 | int(uint8_t(head[at + 1]));
  };
  declared->codec = "jpeg2000";
  declared->bytes_per_sample = 2;
  if (j2k && head.size() >= 42) {
    // SOC, SIZ: Lsiz Rsiz Xsiz Ysiz XOsiz YOsiz XTsiz YTsiz XTOsiz YTOsiz
    // Csiz.
    declared->known = true;
    const int64_t w = int64_t(be32(8)) - int64_t(be32(16));
    const int64_t h = int64_t(be32(12)) - int64_t(be32(20));
    declared->width = int(std::clamp<int64_t>(w, 0, INT32_MAX));
    declared->height = int(std::clamp<int64_t>(h, 0, INT32_MAX));
    declared->channels = be16(40);
    return true;
  }
  const std::string_view text(head.data(), head.size());
  const size_t at = text.find("ihdr");
  if (jp2 && at != std::string_view::npos && at + 14 <= head.size()) {
    declared->known = true;
    declared->height = int(std::min<uint32_t>(be32(at + 4), INT32_MAX));
    declared->width = int(std::min<uint32_t>(be32(at + 8), INT32_MAX));
    declared->channels = be16(at + 12);
  }
  return true;
}

// DPX: OpenImageIO's reader allocates from the headers on open (found by
// tests/fuzz/image_fuzzer): a line of the declared width (5.6 GB for a
// 2.8 KB file) and a buffer of the user data size the file header
// declares (2.2 GB for a 2.1 KB file). The size, with up to 4 channels of
// 16 bits, is checked against the budget first, and user data must fit in
// the file. User data size at 32, pixels per line at 772, lines per
// element at 776, in the file's byte order ("SDPX" big-endian, "XPDS"
// little-endian); 0 and 0xffffffff mean none.
bool PrecheckDpx(int fd, int64_t file_size, const unsigned char* u,
                 DeclaredSize* declared) {
  unsigned char user[4];
  unsigned char h[8];
  declared->known = true;
  declared->codec = "dpx";
  declared->channels = 4;
  declared->bytes_per_sample = 2;
  if (file_size < 780 || !ReadAt(fd, 32, user, 4) || !ReadAt(fd, 772, h, 8)) {
    declared->error = "DPX file is too short for its header";
    return false;
  }
  const bool be = u[0] == 'S';
  auto u32 = [be](const unsigned char* b) {
    return be ? uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 |
                    uint32_t(b[2]) << 8 | uint32_t(b[3])
              : uint32_t(b[3]) << 24 | uint32_t(b[2]) << 16 |
                    uint32_t(b[1]) << 8 | uint32_t(b[0]);
  };
  const uint32_t user_size = u32(user);
  if (user_size != 0 && user_size != 0xffffffffu && user_size > file_size) {
    declared->error = "DPX file declares " + std::to_string(user_size) +
                      " bytes of user data in a file of " +
                      std::to_string(file_size);
    return false;
  }
  declared->width = int(std::min<uint32_t>(u32(h), INT32_MAX));
  declared->height = int(std::min<uint32_t>(u32(h + 4), INT32_MAX));
  return true;
}

}  // namespace

bool PrecheckHeader(int fd, int64_t file_size, std::string_view magic,
                    DeclaredSize* declared) {
  *declared = DeclaredSize{};
  const auto* u = reinterpret_cast<const unsigned char*>(magic.data());
  // GIF (giflib takes any file that starts with "GIF"): the logical screen
  // is the reader's canvas, width x height x RGBA, allocated on open.
  if (magic.size() >= 10 && magic.substr(0, 3) == "GIF") {
    declared->known = true;
    declared->codec = "gif";
    declared->width = u[6] | (u[7] << 8);
    declared->height = u[8] | (u[9] << 8);
    declared->channels = 4;
    declared->bytes_per_sample = 1;
    return true;
  }
  if (magic.size() >= 16 && magic.substr(0, 4) == "RIFF" &&
      magic.substr(8, 4) == "WEBP") {
    return PrecheckWebp(fd, file_size, declared);
  }
  static constexpr unsigned char kJp2[12] = {0,   0,   0,    0x0c, 'j',  'P',
                                             ' ', ' ', '\r', '\n', 0x87, '\n'};
  const bool j2k = magic.size() >= 4 && u[0] == 0xff && u[1] == 0x4f &&
                   u[2] == 0xff && u[3] == 0x51;
  const bool jp2 = magic.size() >= 12 && std::memcmp(u, kJp2, 12) == 0;
  if (j2k || jp2) return PrecheckJpeg2000(fd, file_size, j2k, jp2, declared);
  if (magic.size() >= 4 &&
      ((u[0] == 'I' && u[1] == 'I' && u[2] == 42 && u[3] == 0) ||
       (u[0] == 'M' && u[1] == 'M' && u[2] == 0 && u[3] == 42))) {
    std::string why;
    if (!CheckTiffStrips(fd, file_size, &why)) {
      declared->error = why;
      return false;
    }
    return true;
  }
  if (magic.size() >= 4 &&
      (std::memcmp(u, "SDPX", 4) == 0 || std::memcmp(u, "XPDS", 4) == 0)) {
    return PrecheckDpx(fd, file_size, u, declared);
  }
  // JPEG: the start-of-image marker alone (the decoder skips any bytes
  // after it until the next marker; found by tests/fuzz/image_fuzzer).
  if (magic.size() >= 2 && u[0] == 0xff && u[1] == 0xd8) {
    std::string why;
    if (!CheckJpegMetadata(fd, file_size, &why)) {
      declared->error = "JPEG file: " + why;
      return false;
    }
    return true;
  }
  if (magic.size() >= 8 && u[0] == 0x76 && u[1] == 0x2f && u[2] == 0x31 &&
      u[3] == 0x01) {
    return PrecheckExr(fd, file_size, declared);
  }
  return true;
}

}  // namespace relief::stimuli::internal
