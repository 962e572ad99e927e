#include "terranav/core/output_transaction.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "terranav/core/error.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Canonical(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) return fs::absolute(path).lexically_normal().string();
  return p.string();
}

// The folder a relative or absolute file path is in ("." for a bare name).
fs::path ParentOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

void RemoveQuietly(const std::string& path, bool folder) {
  std::error_code ec;
  if (folder) {
    fs::remove_all(path, ec);
  } else {
    fs::remove(path, ec);
  }
}

}  // namespace

bool PathIsWithin(const std::string& path, const std::string& folder) {
  const fs::path p(path), f(folder);
  auto pi = p.begin();
  for (auto fi = f.begin(); fi != f.end(); ++fi, ++pi) {
    if (fi->empty() && std::next(fi) == f.end()) break;  // a trailing separator
    if (pi == p.end() || *pi != *fi) return false;
  }
  return true;
}

OutputTransaction::~OutputTransaction() {
  for (const Output& o : outputs_) {
    if (!o.committed) RemoveQuietly(o.temporary, o.folder);
  }
  if (!committed_) {
    std::error_code ec;
    for (auto it = created_parents_.rbegin(); it != created_parents_.rend(); ++it)
      fs::remove(*it, ec);  // only when empty
  }
}

void OutputTransaction::AddInput(const std::string& path, const std::string& what) {
  if (path.empty()) return;
  Input in;
  in.path = path;
  in.what = what;
  in.canonical = Canonical(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    in.exists = true;
    in.is_folder = S_ISDIR(st.st_mode);
    in.device = static_cast<unsigned long long>(st.st_dev);
    in.inode = static_cast<unsigned long long>(st.st_ino);
  }
  inputs_.push_back(in);
}

void OutputTransaction::CheckNotInput(const std::string& path, const std::string& what,
                                      bool folder) const {
  const std::string canonical = Canonical(path);
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  for (const Input& in : inputs_) {
    const bool same_file = exists && in.exists && in.device == st.st_dev && in.inode == st.st_ino;
    TN_CHECK(!same_file && canonical != in.canonical, InvalidArgument,
             what << " " << path << ": is the input " << in.what << " (" << in.path
                  << "); refusing to overwrite an input");
    TN_CHECK(!(folder && PathIsWithin(in.canonical, canonical)), InvalidArgument,
             what << " " << path << ": contains the input " << in.what << " (" << in.path
                  << "); refusing to replace a folder holding an input");
    TN_CHECK(!(in.is_folder && exists && PathIsWithin(canonical, in.canonical)), InvalidArgument,
             what << " " << path << ": exists inside the input folder " << in.what << " ("
                  << in.path << "); refusing to overwrite part of an input");
  }
}

void OutputTransaction::CheckNotOutput(const std::string& canonical, const std::string& what,
                                       bool folder) const {
  for (const Output& o : outputs_) {
    TN_CHECK(canonical != o.canonical, InvalidArgument,
             what << " " << canonical << ": is also the output " << o.what
                  << "; every output needs its own path");
    TN_CHECK(!(o.folder && PathIsWithin(canonical, o.canonical)), InvalidArgument,
             what << " " << canonical << ": lies inside the output folder " << o.what << " ("
                  << o.path << "), which is replaced whole");
    TN_CHECK(!(folder && PathIsWithin(o.canonical, canonical)), InvalidArgument,
             what << " " << canonical << ": contains the output " << o.what << " (" << o.path
                  << "); a folder output is replaced whole");
  }
}

std::string OutputTransaction::TemporaryName(const std::string& path, bool keep_extension) const {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "." + std::string.
  std::string name(1, '.');
  name += keep_extension ? p.stem().string() : p.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += '-';
  name += std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
  if (keep_extension) name += p.extension().string();
  return (ParentOf(path) / name).string();
}

std::string OutputTransaction::AddFile(const std::string& path, const std::string& what,
                                       const std::vector<std::string>& extensions) {
  TN_CHECK(!path.empty(), InvalidArgument, what << ": the path is empty");
  std::error_code ec;
  TN_CHECK(!fs::is_directory(path, ec), InvalidArgument,
           what << " " << path << ": is a folder; expected a file name");
  TN_CHECK(fs::path(path).has_filename(), InvalidArgument,
           what << " " << path << ": expected a file name, not a folder");
  const fs::path parent = ParentOf(path);
  TN_CHECK(fs::is_directory(parent, ec), InvalidArgument,
           what << " " << path << ": folder " << parent.string() << " does not exist");
  if (!extensions.empty()) {
    const std::string ext = Lower(fs::path(path).extension().string());
    if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) {
      std::string list;
      for (const std::string& e : extensions) {
        if (!list.empty()) list += ", ";
        list += e;
      }
      TN_THROW(InvalidArgument, what << " " << path << ": unsupported extension '" << ext
                                     << "' (use " << list << ")");
    }
  }
  TN_CHECK(::access(parent.c_str(), W_OK) == 0, IoError,
           what << " " << path << ": cannot write in folder " << parent.string() << " ("
                << std::strerror(errno) << ")");
  CheckNotInput(path, what, false);
  const std::string canonical = Canonical(path);
  CheckNotOutput(canonical, what, false);
  Output o;
  o.path = path;
  o.what = what;
  o.canonical = canonical;
  o.temporary = TemporaryName(path, true);
  outputs_.push_back(o);
  return outputs_.back().temporary;
}

std::string OutputTransaction::AddFolder(const std::string& path, const std::string& what,
                                         const std::string& marker) {
  TN_CHECK(!path.empty(), InvalidArgument, what << ": the path is empty");
  std::error_code ec;
  // A trailing separator names the same folder.
  std::string clean = path;
  while (clean.size() > 1 && clean.back() == '/') clean.pop_back();
  if (fs::exists(clean, ec)) {
    TN_CHECK(fs::is_directory(clean, ec), InvalidArgument,
             what << " " << path << ": is a file; expected a folder");
    const bool empty = fs::is_empty(clean, ec);
    TN_CHECK(empty || fs::exists(fs::path(clean) / marker, ec), InvalidArgument,
             what << " " << path << ": exists and holds no " << marker
                  << ", so it is not a previous output of this command; refusing to replace it "
                     "(remove it or choose another folder)");
  }
  // Missing parent folders are made (as `mkdir -p` would) and removed again on failure.
  const fs::path parent = ParentOf(clean);
  std::vector<fs::path> missing;
  fs::path existing = parent;
  while (!fs::exists(existing, ec) && existing.has_relative_path() && existing != ".") {
    missing.push_back(existing);
    existing = existing.has_parent_path() ? existing.parent_path() : fs::path(".");
  }
  if (existing.empty()) existing = ".";
  TN_CHECK(fs::is_directory(existing, ec), InvalidArgument,
           what << " " << path << ": " << existing.string() << " is not a folder");
  TN_CHECK(::access(existing.c_str(), W_OK) == 0, IoError,
           what << " " << path << ": cannot write in folder " << existing.string() << " ("
                << std::strerror(errno) << ")");
  CheckNotInput(clean, what, true);
  const std::string canonical = Canonical(clean);
  CheckNotOutput(canonical, what, true);
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    fs::create_directory(*it, ec);
    TN_CHECK(!ec, IoError,
             what << " " << path << ": cannot create folder " << it->string() << " ("
                  << ec.message() << ")");
    created_parents_.push_back(it->string());
  }
  Output o;
  o.path = clean;
  o.what = what;
  o.canonical = canonical;
  o.folder = true;
  o.temporary = TemporaryName(clean, false);
  fs::create_directory(o.temporary, ec);
  TN_CHECK(!ec, IoError,
           what << " " << path << ": cannot create " << o.temporary << " (" << ec.message() << ")");
  outputs_.push_back(o);
  return outputs_.back().temporary;
}

const std::string& OutputTransaction::TemporaryOf(const std::string& path) const {
  for (const Output& o : outputs_) {
    if (o.path == path) return o.temporary;
  }
  TN_THROW(InvalidArgument, path << ": not an output of this transaction");
}

void OutputTransaction::Commit() {
  TN_CHECK(!committed_, InvalidArgument, "OutputTransaction: committed twice");
  std::error_code ec;
  for (const Output& o : outputs_) {
    TN_CHECK(o.folder ? fs::is_directory(o.temporary, ec) : fs::is_regular_file(o.temporary, ec),
             IoError,
             o.what << " " << o.path << ": was not written (no " << o.temporary
                    << "); nothing was replaced");
  }
  for (Output& o : outputs_) {
    if (o.folder && fs::exists(o.path, ec)) {
      // One atomic exchange where the kernel has it; else two renames.
      if (::renameat2(AT_FDCWD, o.temporary.c_str(), AT_FDCWD, o.path.c_str(), RENAME_EXCHANGE) ==
          0) {
        o.committed = true;
        RemoveQuietly(o.temporary, true);  // now the previous version
        continue;
      }
      const std::string old = TemporaryName(o.path, false);
      fs::rename(o.path, old, ec);
      TN_CHECK(!ec, IoError,
               o.what << " " << o.path << ": cannot move the previous version aside ("
                      << ec.message() << ")");
      fs::rename(o.temporary, o.path, ec);
      if (ec) {
        std::error_code ec2;
        fs::rename(old, o.path, ec2);
        TN_THROW(IoError, o.what << " " << o.path << ": cannot rename " << o.temporary
                                 << " into place (" << ec.message() << ")");
      }
      o.committed = true;
      RemoveQuietly(old, true);
      continue;
    }
    fs::rename(o.temporary, o.path, ec);
    TN_CHECK(!ec, IoError,
             o.what << " " << o.path << ": cannot rename " << o.temporary << " into place ("
                    << ec.message() << ")");
    o.committed = true;
  }
  committed_ = true;
}

}  // namespace terranav
