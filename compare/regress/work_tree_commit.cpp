#include "compare/regress/work_tree_commit.h"

#include <openssl/evp.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "compare/run/program.h"
#include "core/bounded_file.h"
#include "core/text.h"

namespace clothcmp {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxGitOutput = std::size_t{64} << 20;
constexpr std::uintmax_t kMaxTrackedFileBytes = std::uintmax_t{256} << 20;

// git in `where`, with what a repository's configuration could make it run turned off:
// the fsmonitor hook (run on reading the index), hooks, the pager; --no-optional-locks so
// that nothing rewrites the index. Only commands that read objects and refs are run.
std::optional<std::string> git(const fs::path& program, const fs::path& where,
                               const std::vector<std::string>& command) {
  std::vector<std::string> args = {"--no-pager", "--no-optional-locks",
                                   "-c",         "core.fsmonitor=false",
                                   "-c",         "core.hooksPath=/dev/null",
                                   "-c",         "core.pager=cat",
                                   "-C",         where.string()};
  args.insert(args.end(), command.begin(), command.end());
  const std::optional<std::string> out = program_output(program, args, kMaxGitOutput);
  if (out && out->size() >= kMaxGitOutput) return std::nullopt;  // cut short: not an answer
  return out;
}

std::vector<std::string> split_at(const std::string& text, char separator) {
  std::vector<std::string> parts;
  for (std::size_t begin = 0; begin < text.size();) {
    const std::size_t end = std::min(text.find(separator, begin), text.size());
    parts.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return parts;
}

// One entry of `git ls-tree -r -z HEAD`: "MODE TYPE OBJECT\tPATH".
struct TreeEntry {
  std::string mode, object, path;
};

std::vector<TreeEntry> parse_tree(const std::string& raw) {
  std::vector<TreeEntry> entries;
  for (const std::string& line : split_at(raw, '\0')) {
    const std::size_t tab = line.find('\t');
    const std::vector<std::string> head = split_at(line.substr(0, std::min(tab, line.size())), ' ');
    if (tab == std::string::npos || head.size() != 3) {
      throw std::runtime_error("git ls-tree: unexpected output");
    }
    entries.push_back({head[0], head[2], line.substr(tab + 1)});
  }
  return entries;
}

// git's name of a blob holding `bytes`: the SHA-1 (or, in a SHA-256 repository, the
// SHA-256) of "blob SIZE\0" and the bytes.
std::string blob_name(const std::string& bytes, bool sha256) {
  const std::string object = "blob " + std::to_string(bytes.size()) + '\0' + bytes;
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned size = 0;
  if (EVP_Digest(object.data(), object.size(), digest, &size, sha256 ? EVP_sha256() : EVP_sha1(),
                 nullptr) != 1) {
    throw std::runtime_error("git object name: digest failed");
  }
  static const char* digits = "0123456789abcdef";
  std::string hex;
  for (unsigned i = 0; i < size; ++i) {
    hex += digits[digest[i] >> 4];
    hex += digits[digest[i] & 15];
  }
  return hex;
}

// Whether the work tree's file (or link) at `entry` holds the blob HEAD has there, its
// bytes as they are: read here (a FIFO or a device is refused unread), never by git,
// which would pass a file through the repository's clean filter, a command of the
// repository's choosing (even `git diff-index` does, for a file changed within the second
// the index was written).
bool same_as_head(const fs::path& top, const TreeEntry& entry, bool sha256) {
  const fs::path file = top / entry.path;
  std::error_code error;
  const fs::file_status status = fs::symlink_status(file, error);
  if (entry.mode == "120000") {
    if (!fs::is_symlink(status)) return false;
    const fs::path target = fs::read_symlink(file, error);
    return !error && blob_name(target.string(), sha256) == entry.object;
  }
  if (entry.mode != "100644" && entry.mode != "100755") return false;
  if (!fs::is_regular_file(status)) return false;
  try {
    return blob_name(read_regular_file(file.string(), kMaxTrackedFileBytes, "a tracked file"),
                     sha256) == entry.object;
  } catch (const BadInput&) {
    return false;  // gone, unreadable or too large to tell
  }
}

// Whether any tracked file differs from HEAD: changed bytes, a file removed or of another
// kind. A submodule is not looked into (that would run git in it).
bool tracked_files_changed(const fs::path& program, const fs::path& top, bool sha256) {
  const std::optional<std::string> raw =
      git(program, top, {"ls-tree", "-r", "-z", "--full-tree", "HEAD"});
  if (!raw) return true;
  for (const TreeEntry& entry : parse_tree(*raw)) {
    if (entry.mode == "160000") continue;
    if (!same_as_head(top, entry, sha256)) return true;
  }
  return false;
}

}  // namespace

Provenance work_tree_commit(const fs::path& dir) {
  fs::path where = fs::absolute(dir);
  while (!where.empty() && !fs::is_directory(where) && where != where.parent_path()) {
    where = where.parent_path();
  }
  const fs::path program = find_program("git");
  const std::string refuse = "--update: " + dir.string() +
                             " is not in a git work tree with a commit; a baseline records the "
                             "commit that made it, so commit first";
  if (program.empty()) throw BadInput(refuse + " (git is not installed)");
  // Two lines: the work tree's top, then HEAD's commit.
  const std::optional<std::string> out =
      git(program, where, {"rev-parse", "--show-toplevel", "--verify", "HEAD"});
  if (!out) throw BadInput(refuse);
  std::string text = *out;
  while (!text.empty() && text.back() == '\n') text.pop_back();
  const std::size_t last_line = text.rfind('\n');
  const std::size_t hash_size = last_line == std::string::npos ? 0 : text.size() - last_line - 1;
  if (hash_size != 40 && hash_size != 64) throw BadInput(refuse);  // SHA-1 or SHA-256
  Provenance p;
  p.commit = text.substr(last_line + 1);
  try {
    p.dirty = tracked_files_changed(program, text.substr(0, last_line), hash_size == 64);
  } catch (const std::runtime_error&) {
    p.dirty = true;  // output not understood: do not claim a clean tree
  }
  return p;
}

}  // namespace clothcmp
