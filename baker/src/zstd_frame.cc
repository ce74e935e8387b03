#include "zstd_frame.h"

#include <zstd.h>

#include <memory>

namespace mocapdb::baker {

namespace {

int WindowLog(size_t bytes) {
  int log = 10;  // zstd's smallest window
  while (log < 30 && (size_t{1} << log) < bytes) ++log;
  return log;
}

struct CCtxFree {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxFree {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

}  // namespace

runtime::Status ZstdCompress(std::string_view bytes, std::string_view prefix, int level,
                             const std::string& what, std::vector<uint8_t>* out) {
  std::unique_ptr<ZSTD_CCtx, CCtxFree> cctx(ZSTD_createCCtx());
  if (cctx == nullptr) return runtime::Status::Error(what + ": zstd: out of memory");
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_contentSizeFlag, 1);
  if (!prefix.empty()) {
    ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_windowLog, WindowLog(prefix.size() + bytes.size()));
    ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_enableLongDistanceMatching, 1);
    ZSTD_CCtx_refPrefix(cctx.get(), prefix.data(), prefix.size());
  }
  out->resize(ZSTD_compressBound(bytes.size()));
  const size_t n = ZSTD_compress2(cctx.get(), out->data(), out->size(), bytes.data(), bytes.size());
  if (ZSTD_isError(n)) {
    return runtime::Status::Error(what + ": zstd: " + std::string(ZSTD_getErrorName(n)));
  }
  out->resize(n);
  return runtime::Status::Ok();
}

bool ZstdFrameHolds(std::span<const uint8_t> frame, uint64_t size) {
  return ZSTD_getFrameContentSize(frame.data(), frame.size()) == size &&
         ZSTD_findFrameCompressedSize(frame.data(), frame.size()) == frame.size();
}

bool ZstdDecompress(std::span<const uint8_t> frame, std::string_view prefix, uint64_t size,
                    std::string* out) {
  if (!ZstdFrameHolds(frame, size)) return false;
  std::unique_ptr<ZSTD_DCtx, DCtxFree> dctx(ZSTD_createDCtx());
  if (dctx == nullptr) return false;
  ZSTD_DCtx_setParameter(dctx.get(), ZSTD_d_windowLogMax, 30);
  if (!prefix.empty()) ZSTD_DCtx_refPrefix(dctx.get(), prefix.data(), prefix.size());
  out->resize(size_t(size));
  const size_t n =
      ZSTD_decompressDCtx(dctx.get(), out->data(), out->size(), frame.data(), frame.size());
  return !ZSTD_isError(n) && n == size;
}

}  // namespace mocapdb::baker
