#pragma once
// Internal to gantrycal::filters: LZF, the compression of PCD's binary_compressed data, through
// liblzf (the reference implementation; lzf.cpp), so that neither the loader nor the PCD writer
// needs pcl_io.
//
// The stream is a series of runs, each starting with a control byte c:
//   c < 32:   c + 1 literal bytes follow;
//   c >= 32:  a back reference: length L = c >> 5 (7: plus the next byte), offset
//             ((c & 31) << 8 | next byte) + 1 back from the output's end; L + 2 bytes are copied
//             (they may overlap what they produce).
#include <cstddef>
#include <cstdint>

namespace gantrycal::filters::detail {

/// Decompresses `in_len` bytes at `in` into `out` (room for `out_len`). Returns the bytes
/// written, or 0 for a corrupt stream (a run beyond the input, the output's room, or before the
/// output's start) or lengths beyond liblzf's 4 GiB; never reads or writes outside the two buffers.
std::size_t lzfDecompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len);

/// The room lzfCompress needs for `in_len` bytes whatever they are (incompressible data grows by
/// one control byte per 32 literals; liblzf promises less than 104 %: 1/16 and a few bytes more).
constexpr std::size_t lzfCompressBound(std::size_t in_len) { return in_len + in_len / 16 + 16; }

/// Compresses `in_len` bytes at `in` into `out` (room for `out_len` >= lzfCompressBound(in_len)).
/// Returns the compressed size (0 when in_len is 0, or the room is too small).
std::size_t lzfCompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len);

}  // namespace gantrycal::filters::detail
