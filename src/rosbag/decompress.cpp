#include "rosbag/decompress.h"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <climits>
#include <memory>
#include <string>

#include "core/error.h"

namespace lidarpr::rosbag {
namespace {

/// The first window a stream decodes into. The declared size comes from the file too, so it
/// is not trusted for the allocation: the window starts near what the compressed bytes can
/// plausibly yield and doubles as they yield more.
constexpr std::size_t kFirstWindowBytes = std::size_t{1} << 20;

/// `out` as the window a streaming decoder writes into. It grows as the stream yields bytes
/// (so a chunk that declares 2 GiB but holds a few bytes allocates a few), up to `wanted`:
/// for the whole chunk (`wanted` == `declared`) one byte more than declared, since a stream
/// that fills that byte yields more than its chunk says; for a prefix (`wanted` < `declared`)
/// exactly `wanted`, and the decoder stops once done().
class OutputWindow {
 public:
  OutputWindow(std::vector<std::uint8_t>& out, std::uint64_t declared, std::uint64_t wanted,
               std::size_t compressed, std::string_view what, std::string_view codec)
      : out_(out),
        declared_(static_cast<std::size_t>(declared)),
        wanted_(static_cast<std::size_t>(wanted)),
        prefix_(wanted < declared),
        limit_(prefix_ ? wanted_ : declared_ + 1),
        what_(what),
        codec_(codec) {
    const std::size_t plausible = compressed > SIZE_MAX / 4 ? SIZE_MAX : compressed * 4;
    out_.resize(std::min(limit_, std::max(plausible, kFirstWindowBytes)));
  }

  /// Where the decoder writes next; grows the window first when the last call filled it.
  std::uint8_t* next() {
    if (produced_ == out_.size()) {
      out_.resize(std::min(limit_, out_.size() > limit_ / 2 ? limit_ : out_.size() * 2));
    }
    return out_.data() + produced_;
  }
  /// Bytes free after next().
  std::size_t room() const { return out_.size() - produced_; }
  bool filled() const { return produced_ == out_.size(); }
  std::size_t produced() const { return produced_; }
  /// A prefix that holds all it wants: the decoder stops (the whole chunk is done only when
  /// its stream ends).
  bool done() const { return prefix_ && produced_ == wanted_; }

  void add(std::size_t bytes) {
    produced_ += bytes;
    if (produced_ > declared_) {
      fail("{}: the {} stream decompresses to more than the {} bytes declared", what_, codec_,
           declared_);
    }
  }

  /// Checks the stream yielded what was wanted (the declared size, or the prefix) and trims
  /// `out` to it.
  void finish() {
    if (produced_ != wanted_) {
      fail("{}: the {} stream decompresses to {} bytes, {} declared", what_, codec_, produced_,
           declared_);
    }
    out_.resize(wanted_);
  }

 private:
  std::vector<std::uint8_t>& out_;
  std::size_t declared_;
  std::size_t wanted_;
  bool prefix_;
  std::size_t limit_;
  std::size_t produced_ = 0;
  std::string_view what_;
  std::string_view codec_;
};

[[noreturn]] void fail_ends_early(std::string_view what, std::string_view codec,
                                  const OutputWindow& window, std::uint64_t declared) {
  fail(
      "{}: the {} stream ends early (truncated): all compressed bytes give {} of the {} bytes "
      "declared",
      what, codec, window.produced(), declared);
}

void copy_stored(const std::uint8_t* data, std::size_t size, std::uint64_t declared,
                 std::uint64_t wanted, std::vector<std::uint8_t>& out, std::string_view what) {
  if (size != declared) {
    fail("{}: {} bytes stored uncompressed, {} declared", what, size, declared);
  }
  out.assign(data, data + wanted);
}

std::string_view bz2_reason(int code) {
  switch (code) {
    case BZ_DATA_ERROR:
      return "corrupt block or CRC mismatch (BZ_DATA_ERROR)";
    case BZ_DATA_ERROR_MAGIC:
      return "not a bzip2 stream: no 'BZh' magic (BZ_DATA_ERROR_MAGIC)";
    case BZ_MEM_ERROR:
      return "out of memory (BZ_MEM_ERROR)";
    case BZ_PARAM_ERROR:
      return "bad parameter (BZ_PARAM_ERROR)";
    default:
      return "unexpected libbz2 result";
  }
}

/// The first `wanted` bytes of the bz2 stream (all `declared` of them when equal).
void decompress_bz2(const std::uint8_t* data, std::size_t size, std::uint64_t declared,
                    std::uint64_t wanted, std::vector<std::uint8_t>& out, std::string_view what) {
  bz_stream stream{};
  if (const int code = BZ2_bzDecompressInit(&stream, 0, 0); code != BZ_OK) {
    fail("{}: cannot start bzip2 decompression: {}", what, bz2_reason(code));
  }
  const std::unique_ptr<bz_stream, void (*)(bz_stream*)> end(
      &stream, [](bz_stream* s) { BZ2_bzDecompressEnd(s); });
  OutputWindow window(out, declared, wanted, size, what, "bz2");
  std::size_t consumed = 0;
  while (!window.done()) {
    std::uint8_t* dst = window.next();
    // libbz2 counts in unsigned int: feed a chunk above 4 GiB in pieces.
    const auto in_piece = static_cast<unsigned>(std::min<std::size_t>(size - consumed, UINT_MAX));
    const auto out_piece = static_cast<unsigned>(std::min<std::size_t>(window.room(), UINT_MAX));
    // libbz2 never writes through next_in; its API predates const.
    stream.next_in = const_cast<char*>(reinterpret_cast<const char*>(data + consumed));
    stream.avail_in = in_piece;
    stream.next_out = reinterpret_cast<char*>(dst);
    stream.avail_out = out_piece;
    const int code = BZ2_bzDecompress(&stream);
    const std::size_t used_in = in_piece - stream.avail_in;
    const std::size_t used_out = out_piece - stream.avail_out;
    consumed += used_in;
    window.add(used_out);
    if (code == BZ_STREAM_END) {
      if (consumed != size) {
        fail(
            "{}: {} bytes of trailing garbage after the bzip2 stream's end (at compressed "
            "byte {})",
            what, size - consumed, consumed);
      }
      break;
    }
    if (code != BZ_OK) {
      fail("{}: corrupt bzip2 stream near compressed byte {}: {}", what, consumed,
           bz2_reason(code));
    }
    if (used_in == 0 && used_out == 0) fail_ends_early(what, "bz2", window, declared);
  }
  window.finish();
}

/// The first `wanted` bytes of the lz4 stream (all `declared` of them when equal).
void decompress_lz4(const std::uint8_t* data, std::size_t size, std::uint64_t declared,
                    std::uint64_t wanted, std::vector<std::uint8_t>& out, std::string_view what) {
  LZ4F_dctx* raw = nullptr;
  if (const std::size_t code = LZ4F_createDecompressionContext(&raw, LZ4F_VERSION);
      LZ4F_isError(code)) {
    fail("{}: cannot start lz4 decompression: {}", what, LZ4F_getErrorName(code));
  }
  const std::unique_ptr<LZ4F_dctx, LZ4F_errorCode_t (*)(LZ4F_dctx*)> context(
      raw, LZ4F_freeDecompressionContext);
  OutputWindow window(out, declared, wanted, size, what, "lz4");
  std::size_t consumed = 0;
  while (!window.done()) {
    std::uint8_t* dst = window.next();
    std::size_t dst_size = window.room();
    std::size_t src_size = size - consumed;
    // 0 once a frame is decoded and flushed; a further frame may follow (the frame format
    // allows concatenation), anything else there fails as a frame of unknown type.
    const std::size_t hint =
        LZ4F_decompress(context.get(), dst, &dst_size, data + consumed, &src_size, nullptr);
    if (LZ4F_isError(hint)) {
      fail("{}: corrupt lz4 frame near compressed byte {}: {}", what, consumed,
           LZ4F_getErrorName(hint));
    }
    consumed += src_size;
    window.add(dst_size);
    if (hint == 0 && consumed == size) break;
    if (src_size == 0 && dst_size == 0 && !window.filled()) {
      fail_ends_early(what, "lz4", window, declared);
    }
  }
  window.finish();
}

/// The first `wanted` bytes of the zstd stream (all `declared` of them when equal).
void decompress_zstd(const std::uint8_t* data, std::size_t size, std::uint64_t declared,
                     std::uint64_t wanted, std::vector<std::uint8_t>& out, std::string_view what) {
  // A single frame that states its size must state the chunk's: say so before decoding.
  const unsigned long long stated = ZSTD_getFrameContentSize(data, size);
  if (stated != ZSTD_CONTENTSIZE_UNKNOWN && stated != ZSTD_CONTENTSIZE_ERROR &&
      ZSTD_findFrameCompressedSize(data, size) == size && stated != declared) {
    fail("{}: the zstd frame says it holds {} bytes, {} declared", what, stated, declared);
  }
  const std::unique_ptr<ZSTD_DCtx, std::size_t (*)(ZSTD_DCtx*)> context(ZSTD_createDCtx(),
                                                                        ZSTD_freeDCtx);
  if (!context) fail("{}: cannot start zstd decompression (out of memory)", what);
  OutputWindow window(out, declared, wanted, size, what, "zstd");
  ZSTD_inBuffer input{data, size, 0};
  while (!window.done()) {
    std::uint8_t* dst = window.next();
    ZSTD_outBuffer output{dst, window.room(), 0};
    const std::size_t consumed_before = input.pos;
    // 0 once a frame is decoded and flushed; further frames may follow (zstd allows
    // concatenation), anything else there fails as an unknown frame.
    const std::size_t hint = ZSTD_decompressStream(context.get(), &output, &input);
    if (ZSTD_isError(hint)) {
      fail("{}: corrupt zstd stream near compressed byte {}: {}", what, consumed_before,
           ZSTD_getErrorName(hint));
    }
    window.add(output.pos);
    if (hint == 0 && input.pos == input.size) break;
    if (input.pos == consumed_before && output.pos == 0 && !window.filled()) {
      fail_ends_early(what, "zstd", window, declared);
    }
  }
  window.finish();
}

void check_declared(std::uint64_t decompressed_size, std::string_view what) {
  if (decompressed_size > kMaxChunkBytes) {
    fail(
        "{}: declares {} bytes decompressed, more than the {} a chunk may hold (a corrupt "
        "size?)",
        what, decompressed_size, kMaxChunkBytes);
  }
}

/// decompress() when `wanted` is `decompressed_size`, else its first `wanted` bytes.
void decode(Compression compression, const std::uint8_t* data, std::size_t size,
            std::uint64_t decompressed_size, std::uint64_t wanted, std::vector<std::uint8_t>& out,
            std::string_view what) {
  check_declared(decompressed_size, what);
  switch (compression) {
    case Compression::kNone:
      return copy_stored(data, size, decompressed_size, wanted, out, what);
    case Compression::kBz2:
      return decompress_bz2(data, size, decompressed_size, wanted, out, what);
    case Compression::kLz4:
      return decompress_lz4(data, size, decompressed_size, wanted, out, what);
    case Compression::kZstd:
      return decompress_zstd(data, size, decompressed_size, wanted, out, what);
  }
  LIDARPR_CHECK(false, "unhandled compression {}", static_cast<int>(compression));
}

}  // namespace

void decompress(Compression compression, const std::uint8_t* data, std::size_t size,
                std::uint64_t decompressed_size, std::vector<std::uint8_t>& out,
                std::string_view what) {
  decode(compression, data, size, decompressed_size, decompressed_size, out, what);
}

void decompress_prefix(Compression compression, const std::uint8_t* data, std::size_t size,
                       std::uint64_t decompressed_size, std::uint64_t prefix_bytes,
                       std::vector<std::uint8_t>& out, std::string_view what) {
  decode(compression, data, size, decompressed_size, std::min(prefix_bytes, decompressed_size), out,
         what);
}

}  // namespace lidarpr::rosbag
