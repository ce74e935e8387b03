#include "mocapdb/importers/file_io.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace mocapdb::importers {

using runtime::Status;

namespace {
Status Errno(const std::string& path, const char* what) {
  return Status::Error(path + ": " + what + ": " + std::strerror(errno));
}
}  // namespace

Status ReadFile(const std::string& path, uint64_t max_bytes, std::string* out) {
  // Non-blocking, so that a FIFO under a motion file's name is refused below instead of waiting
  // forever for a writer (regular files ignore the flag).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return Errno(path, "cannot open");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    Status s = Errno(path, "cannot stat");
    ::close(fd);
    return s;
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return Status::Error(path + ": not a regular file");
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return Status::Error(path + ": file is " + std::to_string(st.st_size) +
                         " bytes, more than the limit of " + std::to_string(max_bytes));
  }
  out->resize(static_cast<size_t>(st.st_size));
  size_t done = 0;
  while (done < out->size()) {
    const ssize_t n = ::read(fd, out->data() + done, out->size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      Status s =
          n < 0 ? Errno(path, "read failed") : Status::Error(path + ": file shrank while read");
      ::close(fd);
      return s;
    }
    done += static_cast<size_t>(n);
  }
  ::close(fd);
  return Status::Ok();
}

void RemoveStaleTemporaries(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const std::string prefix = target.filename().string() + ".tmp-";
  std::error_code ec;
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    // A writer that is still alive (another bake, or ours) keeps its file.
    if (pid == long(::getpid()) || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code remove_ec;
    fs::remove(it->path(), remove_ec);
  }
}

Status WriteFileAtomic(const std::string& path, std::string_view bytes) {
  return WriteFileAtomic(path, std::span<const std::string_view>(&bytes, 1));
}

namespace {

// The file a write replaces: `path`, or with follow_links the file a symbolic link at `path`
// names (the link stays a link; without, the link itself is replaced). Refused where that is not
// a regular file: a rename over a device, a FIFO or a socket replaces the node itself (a bake to
// /dev/full "succeeded" and left a regular file there).
Status WriteTarget(const std::string& path, bool follow_links, std::string* target) {
  *target = path;
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    return errno == ENOENT ? Status::Ok() : Errno(path, "cannot stat");  // ENOENT: a new file
  }
  if (S_ISLNK(st.st_mode)) {
    if (!follow_links) return Status::Ok();
    std::error_code ec;
    const std::filesystem::path resolved = std::filesystem::canonical(path, ec);
    if (ec) {
      return Status::Error(path + ": a symbolic link to no file that can be replaced (" +
                           ec.message() + ")");
    }
    *target = resolved.string();
    if (::stat(target->c_str(), &st) != 0) return Errno(path, "cannot stat");
  }
  if (!S_ISREG(st.st_mode)) {
    return Status::Error(path + ": not a regular file (a write would replace it: give a file)");
  }
  return Status::Ok();
}

// Writes and flushes "<path>.tmp-<pid>"; removes it on failure. `path` is a WriteTarget.
Status WriteTemporary(const std::string& path, std::span<const std::string_view> pieces,
                      std::string* tmp_out) {
  RemoveStaleTemporaries(path);
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno(tmp, "cannot create");
  for (const std::string_view bytes : pieces) {
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        Status s = Errno(tmp, "write failed");
        ::close(fd);
        ::unlink(tmp.c_str());
        return s;
      }
      done += static_cast<size_t>(n);
    }
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    Status s = Errno(tmp, "flush failed");
    ::unlink(tmp.c_str());
    return s;
  }
  *tmp_out = tmp;
  return Status::Ok();
}

// Renames a flushed temporary over path (removing it on failure) and flushes the folder, so
// that the rename itself reaches the disk with the folder's entry.
Status Publish(const std::string& tmp, const std::string& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    Status s = Errno(path, "cannot replace");
    ::unlink(tmp.c_str());
    return s;
  }
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const int dir = ::open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
  return Status::Ok();
}

}  // namespace

Status WriteFileAtomic(const std::string& path, std::span<const std::string_view> pieces) {
  std::string target, tmp;
  if (Status s = WriteTarget(path, true, &target); !s.ok()) return s;
  if (Status s = WriteTemporary(target, pieces, &tmp); !s.ok()) return s;
  return Publish(tmp, target);
}

FileSetWriter::~FileSetWriter() {
  for (const File& f : files_) ::unlink(f.temporary.c_str());
}

Status FileSetWriter::Add(const std::string& path, std::string_view bytes) {
  File f;
  // Not following links: the names come from a database, and a link in the folder must not
  // take a file outside it.
  if (Status s = WriteTarget(path, false, &f.path); !s.ok()) return s;
  if (Status s = WriteTemporary(f.path, std::span<const std::string_view>(&bytes, 1), &f.temporary);
      !s.ok()) {
    return s;
  }
  files_.push_back(std::move(f));
  return Status::Ok();
}

Status FileSetWriter::Commit() {
  Status result = Status::Ok();
  for (const File& f : files_) {
    if (!result.ok()) {
      ::unlink(f.temporary.c_str());
    } else {
      result = Publish(f.temporary, f.path);
    }
  }
  files_.clear();
  return result;
}

}  // namespace mocapdb::importers
