#include "peers.h"

#include <blosc.h>
#include <bzlib.h>
#include <fpzip.h>
#include <lzma.h>
#include <zfp.h>
#include <zstd.h>

#include <cstring>
#include <stdexcept>

namespace mocapdb::bench {

std::vector<uint8_t> CompressText(TextCodec codec, const std::string& text) {
  std::vector<uint8_t> out;
  if (codec == TextCodec::kXz9) {
    out.resize(lzma_stream_buffer_bound(text.size()));
    size_t pos = 0;
    if (lzma_easy_buffer_encode(9, LZMA_CHECK_CRC64, nullptr,
                                reinterpret_cast<const uint8_t*>(text.data()), text.size(),
                                out.data(), &pos, out.size()) != LZMA_OK) {
      throw std::runtime_error("xz failed");
    }
    out.resize(pos);
  } else if (codec == TextCodec::kZstd19) {
    out.resize(ZSTD_compressBound(text.size()));
    const size_t n = ZSTD_compress(out.data(), out.size(), text.data(), text.size(), 19);
    if (ZSTD_isError(n)) throw std::runtime_error("zstd failed");
    out.resize(n);
  } else {
    unsigned int n = static_cast<unsigned int>(text.size() + text.size() / 100 + 600);
    out.resize(n);
    if (BZ2_bzBuffToBuffCompress(reinterpret_cast<char*>(out.data()), &n,
                                 const_cast<char*>(text.data()),
                                 static_cast<unsigned int>(text.size()), 9, 0, 0) != BZ_OK) {
      throw std::runtime_error("bzip2 failed");
    }
    out.resize(n);
  }
  return out;
}

std::string DecompressText(TextCodec codec, const std::vector<uint8_t>& packed, size_t size) {
  std::string out(size, '\0');
  if (codec == TextCodec::kXz9) {
    uint64_t limit = UINT64_MAX;
    size_t in_pos = 0, out_pos = 0;
    if (lzma_stream_buffer_decode(&limit, 0, nullptr, packed.data(), &in_pos, packed.size(),
                                  reinterpret_cast<uint8_t*>(out.data()), &out_pos,
                                  out.size()) != LZMA_OK) {
      throw std::runtime_error("xz decode failed");
    }
  } else if (codec == TextCodec::kZstd19) {
    if (ZSTD_decompress(out.data(), out.size(), packed.data(), packed.size()) != size) {
      throw std::runtime_error("zstd decode failed");
    }
  } else {
    unsigned int n = static_cast<unsigned int>(size);
    if (BZ2_bzBuffToBuffDecompress(out.data(), &n,
                                   reinterpret_cast<char*>(const_cast<uint8_t*>(packed.data())),
                                   static_cast<unsigned int>(packed.size()), 0, 0) != BZ_OK) {
      throw std::runtime_error("bzip2 decode failed");
    }
  }
  return out;
}

namespace {

// fpzip and zfp: one 1D stream per channel, each prefixed with its 4-byte length.
void AppendSized(std::vector<uint8_t>* out, const uint8_t* data, size_t n) {
  const uint32_t size = static_cast<uint32_t>(n);
  const uint8_t* s = reinterpret_cast<const uint8_t*>(&size);
  out->insert(out->end(), s, s + 4);
  out->insert(out->end(), data, data + n);
}

size_t FpzipOne(const float* series, uint32_t n, std::vector<uint8_t>* buffer) {
  buffer->resize(n * 4 + 1024);
  FPZ* fpz = fpzip_write_to_buffer(buffer->data(), buffer->size());
  fpz->type = FPZIP_TYPE_FLOAT;
  fpz->prec = 0;  // lossless
  fpz->nx = static_cast<int>(n);
  fpz->ny = fpz->nz = fpz->nf = 1;
  const size_t bytes = fpzip_write_header(fpz) ? fpzip_write(fpz, series) : 0;
  fpzip_write_close(fpz);
  if (bytes == 0) throw std::runtime_error("fpzip failed");
  return bytes;
}

size_t ZfpOne(float* series, uint32_t n, std::vector<uint8_t>* buffer, bool decompress) {
  zfp_field* field = zfp_field_1d(series, zfp_type_float, n);
  zfp_stream* zfp = zfp_stream_open(nullptr);
  zfp_stream_set_reversible(zfp);
  if (!decompress) buffer->resize(zfp_stream_maximum_size(zfp, field));
  bitstream* stream = stream_open(buffer->data(), buffer->size());
  zfp_stream_set_bit_stream(zfp, stream);
  zfp_stream_rewind(zfp);
  const size_t bytes = decompress ? zfp_decompress(zfp, field) : zfp_compress(zfp, field);
  zfp_field_free(field);
  zfp_stream_close(zfp);
  stream_close(stream);
  if (bytes == 0) throw std::runtime_error("zfp failed");
  return bytes;
}

}  // namespace

std::vector<uint8_t> CompressFloats(FloatCodec codec, std::span<const float> cm, uint32_t frames,
                                    uint32_t channels) {
  std::vector<uint8_t> out, buffer;
  if (codec == FloatCodec::kBloscZstd || codec == FloatCodec::kBloscLz4) {
    out.resize(cm.size_bytes() + BLOSC_MAX_OVERHEAD);
    const int n =
        blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, cm.size_bytes(), cm.data(), out.data(), out.size(),
                           codec == FloatCodec::kBloscZstd ? "zstd" : "lz4", 0, 1);
    if (n <= 0) throw std::runtime_error("blosc failed");
    out.resize(static_cast<size_t>(n));
    return out;
  }
  std::vector<float> series(frames);
  for (uint32_t c = 0; c < channels; ++c) {
    std::memcpy(series.data(), &cm[size_t{c} * frames], frames * 4);
    const size_t n = codec == FloatCodec::kFpzip1D ? FpzipOne(series.data(), frames, &buffer)
                                                   : ZfpOne(series.data(), frames, &buffer, false);
    AppendSized(&out, buffer.data(), n);
  }
  return out;
}

bool DecompressFloats(FloatCodec codec, const std::vector<uint8_t>& packed, uint32_t frames,
                      uint32_t channels, std::span<float> cm) {
  if (codec == FloatCodec::kBloscZstd || codec == FloatCodec::kBloscLz4) {
    return blosc_decompress_ctx(packed.data(), cm.data(), cm.size_bytes(), 1) ==
           static_cast<int>(cm.size_bytes());
  }
  size_t pos = 0;
  std::vector<uint8_t> buffer;
  for (uint32_t c = 0; c < channels; ++c) {
    uint32_t size = 0;
    std::memcpy(&size, &packed[pos], 4);
    pos += 4;
    float* series = &cm[size_t{c} * frames];
    if (codec == FloatCodec::kFpzip1D) {
      FPZ* fpz = fpzip_read_from_buffer(&packed[pos]);
      const bool ok = fpzip_read_header(fpz) && fpzip_read(fpz, series) != 0;
      fpzip_read_close(fpz);
      if (!ok) return false;
    } else {
      buffer.assign(packed.begin() + static_cast<long>(pos),
                    packed.begin() + static_cast<long>(pos + size));
      ZfpOne(series, frames, &buffer, true);
    }
    pos += size;
  }
  return true;
}

}  // namespace mocapdb::bench
