#include "pebbledem/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "pebbledem/core/error.h"

namespace pebbledem {
namespace fs = std::filesystem;

namespace {

// A hidden name in the same folder (so the rename stays on one file system), unique per process
// and call, keeping the extension for writers that pick the format from it.
fs::path TempPathFor(const fs::path& final_path) {
  static std::atomic<unsigned> counter{0};
  const unsigned n = counter.fetch_add(1);
  const std::string name = fmt::format(".{}.tmp-{}-{}{}",
                                       final_path.stem().string(),
                                       static_cast<long>(::getpid()),
                                       n,
                                       final_path.extension().string());
  return final_path.parent_path() / name;
}

void EnsureParent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) {
    throw Error::BadFile(parent.string(), "cannot create folder: " + ec.message());
  }
}

void SyncFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;  // the rename below reports a missing file
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicFile::AtomicFile(fs::path final_path)
    : final_path_(std::move(final_path)), temp_path_(TempPathFor(final_path_)) {
  EnsureParent(final_path_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);  // best effort; nothing under the final name was touched
  }
}

void AtomicFile::Commit() {
  if (committed_) return;
  if (!fs::exists(temp_path_)) {
    throw Error::BadFile(final_path_.string(), "nothing was written to " + temp_path_.string());
  }
  SyncFile(temp_path_);
  std::error_code ec;
  fs::rename(temp_path_, final_path_, ec);
  if (ec) {
    throw Error::BadFile(final_path_.string(),
                         "cannot move the finished file into place: " + ec.message());
  }
  committed_ = true;
}

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) {
      throw Error::BadFile(path.string(),
                           fmt::format("cannot open for writing: {}", std::strerror(errno)));
    }
    write(out);
    out.flush();
    if (!out) {
      throw Error::BadFile(path.string(), "write failed (disk full?)");
    }
  }
  file.Commit();
}

void WriteTextAtomically(const fs::path& path, std::string_view text) {
  WriteFileAtomically(path, [text](std::ostream& out) {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  });
}

namespace {

// `final_folder` as a name with a parent: "." and "out/" become their absolute form.
fs::path Named(const fs::path& final_folder) {
  fs::path p = final_folder.lexically_normal();
  if (p.has_filename()) return p;
  return fs::absolute(p).lexically_normal().parent_path();
}

void Rename(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    throw Error::BadFile(to.string(),
                         "cannot move the finished output into place: " + ec.message());
  }
}

}  // namespace

StagedFolder::StagedFolder(fs::path final_folder) : final_path_(Named(final_folder)) {
  temp_path_ =
      final_path_.parent_path() / fmt::format(".{}.partial", final_path_.filename().string());
  std::error_code ec;
  fs::remove_all(temp_path_, ec);
  fs::create_directories(temp_path_, ec);
  if (ec) {
    throw Error::BadFile(temp_path_.string(), "cannot create folder: " + ec.message());
  }
}

StagedFolder::~StagedFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(temp_path_, ec);  // best effort; nothing under the final name was touched
  }
}

fs::path StagedFolder::FinalPathOf(const fs::path& staged) const {
  return final_path_ / staged.lexically_relative(temp_path_);
}

void StagedFolder::Commit(Mode mode) {
  if (committed_) return;
  if (!fs::exists(final_path_)) {
    Rename(temp_path_, final_path_);
  } else if (mode == Mode::kReplace) {
    // The earlier folder aside, the new one in, the earlier one removed: a kill between the
    // renames leaves the earlier result complete under .NAME.old.
    fs::path old = temp_path_;
    old.replace_extension(".old");
    std::error_code ec;
    fs::remove_all(old, ec);
    Rename(final_path_, old);
    Rename(temp_path_, final_path_);
    fs::remove_all(old, ec);
  } else {
    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(temp_path_)) {
      if (!entry.is_directory()) files.push_back(entry.path());
    }
    // Every name checked before the first file moves, so a clash moves none.
    for (const fs::path& file : files) {
      const fs::path target = FinalPathOf(file);
      if (fs::is_directory(target)) {
        throw Error::BadFile(target.string(), "is a folder: cannot put a file of that name there");
      }
      for (fs::path up = target.parent_path(); up != final_path_ && up != up.parent_path();
           up = up.parent_path()) {
        if (fs::exists(up) && !fs::is_directory(up)) {
          throw Error::BadFile(up.string(), "is a file: cannot make a folder of that name");
        }
      }
    }
    for (const fs::path& file : files) {
      const fs::path target = FinalPathOf(file);
      std::error_code ec;
      fs::create_directories(target.parent_path(), ec);
      Rename(file, target);
    }
    std::error_code ec;
    fs::remove_all(temp_path_, ec);
  }
  committed_ = true;
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error::BadFile(path.string(), "cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error::BadFile(path.string(), "cannot be read");
  return text.str();
}

}  // namespace pebbledem
