// LZF, through liblzf (Marc Lehmann's reference implementation, Debian's liblzf-dev), which PCL's
// own LZF code is derived from: its decompressor checks every run against both buffers (built
// with CHECK_INPUT), so a corrupt binary_compressed PCD is refused, never read beyond.
#include "lzf.h"

#include <lzf.h>

#include <algorithm>
#include <limits>

namespace gantrycal::filters::detail {

namespace {
constexpr std::size_t kMaxLength = std::numeric_limits<unsigned int>::max();  // liblzf's lengths
}  // namespace

std::size_t lzfDecompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len) {
  if (in_len == 0 || in_len > kMaxLength || out_len > kMaxLength) return 0;
  return ::lzf_decompress(in, static_cast<unsigned int>(in_len), out, static_cast<unsigned int>(out_len));
}

std::size_t lzfCompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len) {
  if (in_len == 0 || in_len > kMaxLength) return 0;
  const auto room = static_cast<unsigned int>(std::min(out_len, kMaxLength));
  return ::lzf_compress(in, static_cast<unsigned int>(in_len), out, room);
}

}  // namespace gantrycal::filters::detail
