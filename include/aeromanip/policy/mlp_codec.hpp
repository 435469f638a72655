#pragma once
// Byte-level codec of the AEROMLP weight format (layout in policy/mlp_file_io.hpp and
// docs/mlp.md): magic and version, little-endian u32 / f32 / f64 readers and writers, and the
// CRC-32 (IEEE 802.3, reflected, as zlib.crc32) that closes every file. INIT TIME ONLY
// (std::vector).

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace aeromanip {

constexpr std::uint32_t kMlpFormatVersion = 1;
constexpr char kMlpMagic[8] = {'A', 'E', 'R', 'O', 'M', 'L', 'P', '\0'};

namespace detail {

inline std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

class ByteReader {
 public:
  ByteReader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  bool u32(std::uint32_t& v) {
    if (pos_ + 4 > n_) return false;
    v = std::uint32_t(p_[pos_]) | (std::uint32_t(p_[pos_ + 1]) << 8) |
        (std::uint32_t(p_[pos_ + 2]) << 16) | (std::uint32_t(p_[pos_ + 3]) << 24);
    pos_ += 4;
    return true;
  }
  bool f64(double& v) {
    if (pos_ + 8 > n_) return false;
    std::uint64_t b = 0;
    for (int i = 7; i >= 0; --i) b = (b << 8) | p_[pos_ + std::size_t(i)];
    std::memcpy(&v, &b, 8);
    pos_ += 8;
    return true;
  }
  bool f32(double& v) {
    std::uint32_t b = 0;
    if (!u32(b)) return false;
    float f = 0.0f;
    std::memcpy(&f, &b, 4);
    v = static_cast<double>(f);
    return true;
  }
  bool u16(std::uint16_t& v) {
    if (pos_ + 2 > n_) return false;
    v = std::uint16_t(std::uint32_t(p_[pos_]) | (std::uint32_t(p_[pos_ + 1]) << 8));
    pos_ += 2;
    return true;
  }
  bool f64s(std::vector<double>& v, std::size_t count) {
    v.resize(count);
    for (auto& x : v) {
      if (!f64(x)) return false;
    }
    return true;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

class ByteWriter {
 public:
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(std::uint8_t((v >> (8 * i)) & 0xFFu));
  }
  void f64(double v) {
    std::uint64_t b = 0;
    std::memcpy(&b, &v, 8);
    for (int i = 0; i < 8; ++i) bytes.push_back(std::uint8_t((b >> (8 * i)) & 0xFFu));
  }
  void u16(std::uint16_t v) {
    bytes.push_back(std::uint8_t(v & 0xFFu));
    bytes.push_back(std::uint8_t(v >> 8));
  }
  void f32(float v) {
    std::uint32_t b = 0;
    std::memcpy(&b, &v, 4);
    u32(b);
  }
  std::vector<std::uint8_t> bytes;
};

}  // namespace detail

/// CRC-32 (IEEE, reflected, as zlib.crc32) of a byte range.
inline std::uint32_t mlp_crc32(const std::uint8_t* p, std::size_t n) {
  return detail::crc32_update(0u, p, n);
}

}  // namespace aeromanip
