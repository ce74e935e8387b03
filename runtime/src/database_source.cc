#include "mocapdb/runtime/database_source.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mocapdb::runtime {

namespace {

class FileSource final : public DatabaseSource {
 public:
  explicit FileSource(std::string path) : path_(std::move(path)) {}
  ~FileSource() override {
    if (fd_ >= 0) ::close(fd_);
  }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  Status Open() {
    // Non-blocking: a FIFO is refused below instead of waiting for a writer (regular files
    // ignore the flag).
    fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd_ < 0) return Status::IoError(path_ + ": cannot open: " + std::strerror(errno));
    struct stat file_stat {};
    if (::fstat(fd_, &file_stat) != 0 || !S_ISREG(file_stat.st_mode)) {
      return Status::IoError(path_ + ": not a regular file");
    }
    size_ = static_cast<uint64_t>(file_stat.st_size);
    return Status::Ok();
  }

  const std::string& name() const override { return path_; }
  uint64_t size() const override { return size_; }
  Status Read(uint64_t offset, uint64_t count, uint8_t* out) const override {
    uint64_t done = 0;
    while (done < count) {
      const ssize_t n = ::pread(fd_, out + done, count - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return Status::IoError(path_ + ": read failed: " + std::strerror(errno));
      if (n == 0) return Status::IoError(path_ + ": read failed: the file got shorter");
      done += static_cast<uint64_t>(n);
    }
    return Status::Ok();
  }

 private:
  int fd_ = -1;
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
  // Allocated before the descriptor exists, so that nothing can fail while it is not owned.
  auto source = std::make_unique<FileSource>(path);
  if (Status s = source->Open(); !s.ok()) return s;
  *out = std::move(source);
  return Status::Ok();
}

std::unique_ptr<DatabaseSource> MemorySource(std::span<const uint8_t> bytes, std::string name) {
  return std::make_unique<MemoryBytes>(bytes, std::move(name));
}

}  // namespace mocapdb::runtime
