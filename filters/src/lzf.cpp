// LZF compression and decompression (see lzf.h for the stream's layout).
#include "lzf.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace gantrycal::filters::detail {

namespace {
constexpr std::size_t kMaxLiterals = 32;       // c < 32: c + 1 literals
constexpr std::size_t kMaxOffset = 1u << 13;   // 13 bits of offset, + 1
constexpr std::size_t kMaxMatch = 7 + 255 + 2;  // length code 7 + one extra byte, + 2
constexpr int kHashBits = 14;
}  // namespace

std::size_t lzfDecompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len) {
  std::size_t ip = 0, op = 0;
  while (ip < in_len) {
    const std::size_t c = in[ip++];
    if (c < kMaxLiterals) {
      const std::size_t len = c + 1;
      if (len > in_len - ip || len > out_len - op) return 0;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = c >> 5;
    if (len == 7) {
      if (ip >= in_len) return 0;
      len += in[ip++];
    }
    if (ip >= in_len) return 0;
    const std::size_t back = ((c & 31u) << 8) + in[ip++] + 1;
    len += 2;
    if (back > op || len > out_len - op) return 0;
    const std::uint8_t* ref = out + op - back;
    if (back >= len) {
      std::memcpy(out + op, ref, len);
    } else {
      for (std::size_t k = 0; k < len; ++k) out[op + k] = ref[k];  // overlapping: a repeated pattern
    }
    op += len;
  }
  return op;
}

std::size_t lzfCompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len) {
  if (in_len == 0 || out_len < lzfCompressBound(in_len)) return 0;
  // The last position each 3-byte sequence was seen at, + 1 (0: never).
  std::vector<std::uint32_t> table(std::size_t{1} << kHashBits, 0);
  auto hash = [&](std::size_t p) {
    const std::uint32_t v = (std::uint32_t{in[p]} << 16) | (std::uint32_t{in[p + 1]} << 8) | in[p + 2];
    return static_cast<std::size_t>((v * 2654435761u) >> (32 - kHashBits));
  };
  std::size_t op = 0;
  std::size_t lit_start = 0;  // the pending literals are in[lit_start, ip)
  auto flushLiterals = [&](std::size_t end) {
    while (lit_start < end) {
      const std::size_t len = std::min(kMaxLiterals, end - lit_start);
      out[op++] = static_cast<std::uint8_t>(len - 1);
      std::memcpy(out + op, in + lit_start, len);
      op += len;
      lit_start += len;
    }
  };
  std::size_t ip = 0;
  // in[] positions beyond 2^32 - 2 are not hashed (a PCD block is at most 4 GiB anyway).
  while (ip + 2 < in_len) {
    const std::size_t h = hash(ip);
    const std::size_t seen = table[h];
    table[h] = static_cast<std::uint32_t>(ip + 1);
    if (seen != 0) {
      const std::size_t ref = seen - 1;
      const std::size_t back = ip - ref;
      if (back <= kMaxOffset && in[ref] == in[ip] && in[ref + 1] == in[ip + 1] && in[ref + 2] == in[ip + 2]) {
        const std::size_t max_len = std::min(kMaxMatch, in_len - ip);
        std::size_t len = 3;
        while (len < max_len && in[ref + len] == in[ip + len]) ++len;
        flushLiterals(ip);
        const std::size_t code = len - 2;  // 1..262
        const std::size_t off = back - 1;  // 0..8191
        if (code < 7) {
          out[op++] = static_cast<std::uint8_t>((code << 5) | (off >> 8));
        } else {
          out[op++] = static_cast<std::uint8_t>((7u << 5) | (off >> 8));
          out[op++] = static_cast<std::uint8_t>(code - 7);
        }
        out[op++] = static_cast<std::uint8_t>(off & 0xff);
        // The positions inside the match are remembered too, for the matches that follow.
        for (std::size_t p = ip + 1; p < ip + len && p + 2 < in_len; ++p) table[hash(p)] = static_cast<std::uint32_t>(p + 1);
        ip += len;
        lit_start = ip;
        continue;
      }
    }
    ++ip;
  }
  flushLiterals(in_len);
  return op;
}

}  // namespace gantrycal::filters::detail
