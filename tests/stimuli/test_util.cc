#include "tests/stimuli/test_util.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace relief::testing {

TempDir::TempDir() {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() /
          ("relief-test-" + std::to_string(::getpid()) + "-" +
           std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void WriteTestImage(const std::string& path, int width, int height,
                    int channels, const std::vector<double>& values,
                    const std::string& type) {
  OIIO::TypeDesc td = OIIO::TypeDesc::UINT8;
  if (type == "uint16") td = OIIO::TypeDesc::UINT16;
  if (type == "half") td = OIIO::TypeDesc::HALF;
  if (type == "float") td = OIIO::TypeDesc::FLOAT;
  std::vector<float> f(values.begin(), values.end());
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw std::runtime_error("cannot create " + path);
  OIIO::ImageSpec spec(width, height, channels, td);
  if (!out->open(path, spec) ||
      !out->write_image(OIIO::TypeDesc::FLOAT, f.data()) || !out->close()) {
    throw std::runtime_error("cannot write " + path + ": " + out->geterror());
  }
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::vector<std::string>> TsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, '\t')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

std::vector<std::vector<std::string>> ReadTsv(const std::string& path) {
  return TsvRows(ReadBytes(path));
}

int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

namespace {
uint32_t Crc32(const std::string& data) {
  uint32_t crc = 0xffffffffu;
  for (unsigned char c : data) {
    crc ^= c;
    for (int k = 0; k < 8; ++k)
      crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}
void Put32(std::string* s, uint32_t v) {
  for (int i = 3; i >= 0; --i) s->push_back(char((v >> (8 * i)) & 0xff));
}
}  // namespace

std::string PngHeader(uint32_t width, uint32_t height) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr = "IHDR";
  Put32(&ihdr, width);
  Put32(&ihdr, height);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);  // 8-bit gray
  Put32(&png, 13);
  png += ihdr;
  Put32(&png, Crc32(ihdr));
  // A short IDAT chunk so that readers get past the header.
  const std::string idat = std::string("IDAT") + std::string(16, '\0');
  Put32(&png, 16);
  png += idat;
  Put32(&png, Crc32(idat));
  return png;
}

}  // namespace relief::testing
