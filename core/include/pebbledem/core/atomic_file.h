#pragma once
// Every output file is written atomically: the content goes to a hidden temporary file in the
// same folder, which is renamed over the final name only once it is complete and flushed. An
// interrupted write (an exception, a crash, a kill) leaves the earlier file, if any, untouched
// and nothing half-written under the final name.

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace pebbledem {

// A temporary file beside `final_path` that becomes `final_path` on Commit(). For writers that
// need a file name (an image or mesh library), give them temp_path(); the temporary name keeps
// the extension so format detection by extension still works. Without Commit() the destructor
// removes the temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  // Flushes the temporary file to disk and renames it over the final name. Throws Error if the
  // temporary file is missing or the rename fails.
  void Commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Calls `write` on a stream to a temporary file and renames it into place when `write` returns.
// If `write` throws, or the stream fails, the temporary file is removed, the earlier file at
// `path` is left as it was, and the exception propagates (stream failures as Error). Creates the
// parent folder if needed.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(std::ostream&)>& write);

// Shorthand for text content already in memory.
void WriteTextAtomically(const std::filesystem::path& path, std::string_view text);

// A file's bytes, whole. Throws pebbledem::Error naming the file when it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

// A hidden folder beside `final_folder` (.NAME.partial, in the same parent so that the renames
// stay on one file system) for a command that writes many files: they are written there, with
// the layout they will have under `final_folder`, and moved into place by Commit() once all are
// written. Without Commit() (an error on the way) the destructor removes the staging folder, and
// `final_folder` is as it was: nothing half-written in it, an earlier result not lost. A stale
// staging folder of an earlier, interrupted command is removed first.
class StagedFolder {
 public:
  enum class Mode {
    kReplace,  // `final_folder` becomes the staged folder (its earlier content removed)
    kMerge,    // each staged file goes over its namesake in `final_folder`; the others are kept
  };
  explicit StagedFolder(std::filesystem::path final_folder);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  // Where to write: the folder that becomes (or is merged into) final_path().
  const std::filesystem::path& path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  // The path that `staged` (a path under path()) has after Commit().
  std::filesystem::path FinalPathOf(const std::filesystem::path& staged) const;
  // Moves the staged files into place (see Mode) and removes the staging folder. Throws Error if
  // a rename fails (a staged file whose name is a folder in `final_folder`, say).
  void Commit(Mode mode);

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

}  // namespace pebbledem
