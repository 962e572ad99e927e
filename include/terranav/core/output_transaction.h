// Outputs as one transaction (README.md "Errors, exit codes and limits"): a command declares its
// inputs and outputs before any heavy work, writes every output under a temporary name in its
// destination folder, and renames them all into place only when every output succeeded. A
// failure, an exception or a forgotten Commit() leaves no new file and every previous output
// intact. Folder outputs (tile pyramids, simulated datasets) are built whole in a sibling
// temporary folder and swapped in at Commit().
#pragma once

#include <string>
#include <vector>

namespace terranav {

class OutputTransaction {
 public:
  OutputTransaction() = default;
  // Removes every temporary file and folder that Commit() did not rename into place.
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  // Declares a file or folder the command reads; `what` names it in messages ("--rig",
  // "left image"). No output may be it, lie in it (a folder) or contain it.
  void AddInput(const std::string& path, const std::string& what);

  // Declares an output file and returns the temporary path to write it to: a hidden name in the
  // same folder with the same extension (format-by-extension writers keep working), created by
  // the caller. Throws InvalidArgument naming `what`, the path and the rule when the path is
  // empty or an existing folder, its folder does not exist, its extension is not one of
  // `extensions` (lower-case with the dot; empty: any), it is an input (the same file by path or
  // inode), an existing file inside an input folder, or another output; IoError when its folder
  // is not writable.
  std::string AddFile(const std::string& path, const std::string& what,
                      const std::vector<std::string>& extensions = {});

  // Declares an output folder built whole and returns a new, empty sibling temporary folder to
  // build it in; Commit() puts it in place of `path`, removing the previous version. An existing
  // `path` must be a folder that is empty or holds `marker` (a file of a previous output of the
  // same kind, e.g. "index.json"), so that a mistyped path never replaces unrelated files; it
  // must not contain an input or another output. Missing parent folders are made (and removed
  // again when the transaction fails). Same errors as AddFile.
  std::string AddFolder(const std::string& path, const std::string& what,
                        const std::string& marker);

  // Renames every output into place, in the order declared (each rename is atomic; an existing
  // folder is exchanged with its new version in one step where the kernel supports it). Throws
  // IoError naming the output whose temporary is missing or cannot be renamed; the temporaries
  // not yet renamed are then removed.
  void Commit();

  // The temporary path of a declared output (file or folder), by its final path.
  const std::string& TemporaryOf(const std::string& path) const;

 private:
  struct Input {
    std::string path, what, canonical;
    bool exists = false, is_folder = false;
    unsigned long long device = 0, inode = 0;
  };
  struct Output {
    std::string path, what, canonical, temporary;
    bool folder = false, committed = false;
  };
  void CheckNotInput(const std::string& path, const std::string& what, bool folder) const;
  void CheckNotOutput(const std::string& canonical, const std::string& what, bool folder) const;
  std::string TemporaryName(const std::string& path, bool keep_extension) const;

  std::vector<Input> inputs_;
  std::vector<Output> outputs_;
  std::vector<std::string> created_parents_;  // by AddFolder, outermost first
  bool committed_ = false;
};

// True when `path` lies inside folder `folder` or is it (both canonical or weakly canonical).
bool PathIsWithin(const std::string& path, const std::string& folder);

}  // namespace terranav
