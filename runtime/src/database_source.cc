#include "mocapdb/runtime/database_source.h"

#ifdef _WIN32
#ifndef NOMINMAX
#define NOMINMAX
#endif
#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#include <windows.h>
#else
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#endif

#include <algorithm>
#include <cstring>
#include <iterator>

namespace mocapdb::runtime {

namespace {

// The platform's file calls, each small: open a regular file, read at an offset without a file
// position (so that reads from many threads do not interfere), close.
#ifdef _WIN32

using FileHandle = HANDLE;
const FileHandle kNoFile = INVALID_HANDLE_VALUE;

// The system's text for the calling thread's last error, as strerror gives it elsewhere, in
// UTF-8 like every message of the runtime (the ANSI text of a localized system would not be).
std::string LastErrorText() {
  const DWORD code = GetLastError();
  wchar_t text[256] = L"";
  DWORD n = FormatMessageW(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, nullptr,
                           code, 0, text, DWORD(std::size(text)), nullptr);
  while (n > 0 && (text[n - 1] == L'\n' || text[n - 1] == L'\r' || text[n - 1] == L'.')) --n;
  char utf8[768];
  const int bytes =
      n > 0 ? WideCharToMultiByte(CP_UTF8, 0, text, int(n), utf8, sizeof utf8, nullptr, nullptr)
            : 0;
  return bytes > 0 ? std::string(utf8, size_t(bytes)) : "error " + std::to_string(code);
}

// Paths are UTF-8, as everywhere in the runtime; the wide API takes any of them.
bool Utf8ToWide(const std::string& path, std::wstring* out) {
  const int n =
      MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path.data(), int(path.size()), nullptr, 0);
  if (n <= 0 && !path.empty()) return false;
  out->assign(size_t(n), L'\0');
  return path.empty() || MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path.data(),
                                             int(path.size()), out->data(), n) == n;
}

// Other processes may read the file, and rename or delete it (as a bake replacing it does),
// while it is open.
Status OpenRegularFile(const std::string& path, FileHandle* file, uint64_t* size) {
  std::wstring wide;
  if (!Utf8ToWide(path, &wide)) return Status::IoError(path + ": cannot open: not UTF-8");
  const DWORD attributes = GetFileAttributesW(wide.c_str());
  if (attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY) != 0) {
    return Status::IoError(path + ": not a regular file");
  }
  *file = CreateFileW(wide.c_str(), GENERIC_READ, FILE_SHARE_READ | FILE_SHARE_DELETE, nullptr,
                      OPEN_EXISTING, FILE_ATTRIBUTE_NORMAL, nullptr);
  if (*file == kNoFile) return Status::IoError(path + ": cannot open: " + LastErrorText());
  LARGE_INTEGER bytes{};
  if (GetFileType(*file) != FILE_TYPE_DISK || !GetFileSizeEx(*file, &bytes)) {
    return Status::IoError(path + ": not a regular file");
  }
  *size = static_cast<uint64_t>(bytes.QuadPart);
  return Status::Ok();
}

// ReadFile with an OVERLAPPED offset on a synchronous handle is Windows' pread. Returns the
// bytes read (0 at the end of the file), or -1 with the reason in `error`.
int64_t ReadAt(FileHandle file, uint64_t offset, uint64_t count, uint8_t* out, std::string* error) {
  OVERLAPPED where{};
  where.Offset = static_cast<DWORD>(offset);
  where.OffsetHigh = static_cast<DWORD>(offset >> 32);
  DWORD n = 0;
  const DWORD want = static_cast<DWORD>(std::min<uint64_t>(count, DWORD{1} << 30));
  if (!ReadFile(file, out, want, &n, &where) && GetLastError() != ERROR_HANDLE_EOF) {
    *error = LastErrorText();
    return -1;
  }
  return n;
}

void CloseFile(FileHandle file) { CloseHandle(file); }

#else

using FileHandle = int;
constexpr FileHandle kNoFile = -1;

Status OpenRegularFile(const std::string& path, FileHandle* file, uint64_t* size) {
  // Non-blocking: a FIFO is refused below instead of waiting for a writer (regular files
  // ignore the flag).
  *file = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (*file < 0) return Status::IoError(path + ": cannot open: " + std::strerror(errno));
  struct stat file_stat {};
  if (::fstat(*file, &file_stat) != 0 || !S_ISREG(file_stat.st_mode)) {
    return Status::IoError(path + ": not a regular file");
  }
  *size = static_cast<uint64_t>(file_stat.st_size);
  return Status::Ok();
}

int64_t ReadAt(FileHandle file, uint64_t offset, uint64_t count, uint8_t* out, std::string* error) {
  for (;;) {
    const ssize_t n = ::pread(file, out, count, static_cast<off_t>(offset));
    if (n >= 0) return n;
    if (errno != EINTR) {
      *error = std::strerror(errno);
      return -1;
    }
  }
}

void CloseFile(FileHandle file) { ::close(file); }

#endif

class FileSource final : public DatabaseSource {
 public:
  explicit FileSource(std::string path) : path_(std::move(path)) {}
  ~FileSource() override {
    if (file_ != kNoFile) CloseFile(file_);
  }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  Status Open() { return OpenRegularFile(path_, &file_, &size_); }

  const std::string& name() const override { return path_; }
  uint64_t size() const override { return size_; }
  Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
    uint64_t done = 0;
    while (done < count) {
      std::string error;
      const int64_t n = ReadAt(file_, offset + done, count - done, out + done, &error);
      if (n < 0) return Status::IoError(path_ + ": read failed: " + error);
      if (n == 0) return Status::IoError(path_ + ": read failed: the file got shorter");
      done += static_cast<uint64_t>(n);
    }
    return Status::Ok();
  }

 private:
  FileHandle file_ = kNoFile;
  std::string path_;
  uint64_t size_ = 0;
};

class MemoryBytes final : public DatabaseSource {
 public:
  MemoryBytes(std::span<const uint8_t> bytes, std::string name)
      : bytes_(bytes), name_(std::move(name)) {}
  const std::string& name() const override { return name_; }
  uint64_t size() const override { return bytes_.size(); }
  Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
    if (offset > bytes_.size() || count > bytes_.size() - offset) {
      return Status::Error(name_ + ": read past the end of the bytes");
    }
    if (count != 0) std::memcpy(out, bytes_.data() + offset, count);
    return Status::Ok();
  }
  std::span<const uint8_t> View(uint64_t offset, uint64_t count) const override {
    if (offset > bytes_.size() || count > bytes_.size() - offset) return {};
    return bytes_.subspan(offset, count);
  }

 private:
  std::span<const uint8_t> bytes_;
  std::string name_;
};

}  // namespace

Status OpenFileSource(const std::string& path, std::unique_ptr<DatabaseSource>* out) {
  // Allocated before the file is open, so that nothing can fail while it is not owned.
  auto source = std::make_unique<FileSource>(path);
  if (Status s = source->Open(); !s.ok()) return s;
  *out = std::move(source);
  return Status::Ok();
}

std::unique_ptr<DatabaseSource> MemorySource(std::span<const uint8_t> bytes, std::string name) {
  return std::make_unique<MemoryBytes>(bytes, std::move(name));
}

}  // namespace mocapdb::runtime
