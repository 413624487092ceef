#include "core/file_set.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include "core/bounded_file.h"
#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {
namespace fs = std::filesystem;

namespace {

constexpr std::uintmax_t kJournalBytes = std::uintmax_t{16} << 20;
constexpr std::size_t kJournalEntries = 1'000'000;
constexpr int kStaleDepth = 1;  // DIR and DIR/obj/: where the tool writes temporaries

std::string temporary_name(const fs::path& path) {
  return path.string() + ".tmp-" + std::to_string(::getpid());
}

// The PID of a temporary's name, NAME.tmp-PID; 0 for any other name.
pid_t temporary_pid(const std::string& name) {
  const std::size_t at = name.rfind(".tmp-");
  if (at == std::string::npos || at == 0) return 0;
  const std::string digits = name.substr(at + 5);
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != digits.npos)
    return 0;
  return static_cast<pid_t>(std::stol(digits));
}

// Removes a file, a link or (removing what it holds, never following a link) a directory.
void remove_entry(const fs::path& path) {
  std::error_code error;
  if (fs::is_directory(fs::symlink_status(path, error))) {
    fs::remove_all(path, error);
  } else {
    fs::remove(path, error);
  }
  if (error) throw std::runtime_error(path.string() + ": cannot remove: " + error.message());
}

// CLOTHCMP_FAULT_COMMIT_STEP=N:SIGNAL: {N, the signal}; {-1, 0} without it.
std::pair<int, int> commit_fault() {
  const char* fault = std::getenv("CLOTHCMP_FAULT_COMMIT_STEP");
  if (fault == nullptr) return {-1, 0};
  const std::string text = fault;
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) return {-1, 0};
  const std::string name = text.substr(colon + 1);
  const int signal = name == "KILL"   ? SIGKILL
                     : name == "INT"  ? SIGINT
                     : name == "TERM" ? SIGTERM
                     : name == "HUP"  ? SIGHUP
                                      : 0;
  return {std::atoi(text.substr(0, colon).c_str()), signal};
}

// `path` relative to `dir`, for the journal; every file of a set is under its directory.
std::string journal_path(const fs::path& dir, const fs::path& path) {
  const fs::path relative = path.lexically_normal().lexically_relative(dir.lexically_normal());
  const std::string text = relative.string();
  if (text.empty() || text == "." || text.starts_with("..")) {
    throw std::logic_error(path.string() + ": a file of a set outside its directory " +
                           dir.string());
  }
  return text;
}

// A journal's path, checked: relative, inside `dir`, under real directories only.
fs::path checked_path(const JsonInput& input, const fs::path& dir, const nlohmann::json& value,
                      const std::string& where) {
  const fs::path relative(input.text(value, where));
  if (relative.empty() || relative.is_absolute()) {
    input.fail(where, "a path relative to its directory", describe_json(value));
  }
  fs::path at = dir;
  for (auto part = relative.begin(); part != relative.end(); ++part) {
    if (*part == ".." || *part == "." || part->empty()) {
      input.fail(where, "a path inside its directory", describe_json(value));
    }
    if (std::next(part) == relative.end()) break;
    at /= *part;
    struct stat info {};
    if (::lstat(at.c_str(), &info) != 0 || !S_ISDIR(info.st_mode)) {
      input.fail(where,
                 "a path under directories (" + at.string() + " is " + file_kind_at(at) + ")",
                 describe_json(value));
    }
  }
  return dir / relative;
}

}  // namespace

struct FileSet::Entry {
  fs::path destination;
  fs::path temporary;
  std::unique_ptr<AtomicFile> file;           // a file the set writes itself
  std::unique_ptr<RemoveOnSignal> on_signal;  // the temporary another writes, or a directory
  bool directory = false;
  ~Entry();  // an uncommitted one's temporary removed
};

FileSet::Entry::~Entry() {
  if (file || !on_signal) return;  // an AtomicFile removes its own temporary
  std::error_code ignored;
  fs::remove_all(temporary, ignored);
  on_signal->release();
}

FileSet::FileSet() = default;
FileSet::~FileSet() = default;

void FileSet::drop(const fs::path& path) {
  std::erase_if(entries_, [&](const auto& entry) { return entry->destination == path; });
}

bool FileSet::writes(const fs::path& path) const {
  return std::any_of(entries_.begin(), entries_.end(),
                     [&](const auto& entry) { return entry->destination == path; });
}

AtomicFile& FileSet::add(const fs::path& path) {
  auto& entry = entries_.emplace_back(std::make_unique<Entry>());
  entry->destination = path;
  entry->file = std::make_unique<AtomicFile>(path);
  entry->temporary = entry->file->temporary();
  return *entry->file;
}

void FileSet::add(const fs::path& path, std::string_view bytes) {
  AtomicFile& file = add(path);
  file.write(bytes);
  file.finish();
}

// A new entry for `path`, where `allowed` ("a regular file", "a directory") or nothing is;
// its temporary's name freed of a dead process's file of that name, or a planted one.
FileSet::Entry& FileSet::add_entry(const fs::path& path, std::string_view allowed) {
  const std::string found = file_kind_at(path);
  if (found != "nothing" && found != allowed) {
    throw BadInput(path.string() + ": expected " + std::string(allowed) +
                   " or nothing there, found " + found + "; not replaced");
  }
  auto& entry = entries_.emplace_back(std::make_unique<Entry>());
  entry->destination = path;
  entry->temporary = temporary_name(path);
  remove_entry(entry->temporary);
  return *entry;
}

fs::path FileSet::add_written_elsewhere(const fs::path& path) {
  Entry& entry = add_entry(path, "a regular file");
  entry.on_signal = std::make_unique<RemoveOnSignal>(entry.temporary, RemoveOnSignal::Kind::file);
  return entry.temporary;
}

fs::path FileSet::add_directory(const fs::path& path) {
  Entry& entry = add_entry(path, "a directory");
  entry.directory = true;
  entry.on_signal =
      std::make_unique<RemoveOnSignal>(entry.temporary, RemoveOnSignal::Kind::directory);
  if (::mkdir(entry.temporary.c_str(), 0777) != 0) {
    throw std::runtime_error(entry.temporary.string() + ": cannot create: " + std::strerror(errno));
  }
  return entry.temporary;
}

void FileSet::remove_on_commit(const fs::path& path) { stale_.push_back(path); }

void FileSet::commit() {
  if (entries_.empty()) {
    for (const fs::path& path : stale_) remove_entry(path);
    stale_.clear();
    return;
  }
  for (const auto& entry : entries_) {  // everything written before anything moves
    if (entry->file) entry->file->finish();
    if (!entry->file && !entry->directory && file_kind_at(entry->temporary) != "a regular file") {
      throw std::runtime_error(entry->destination.string() + ": its writer left no file at " +
                               entry->temporary.string());
    }
  }
  const fs::path dir = entries_.back()->destination.parent_path();
  nlohmann::json renames = nlohmann::json::array();
  nlohmann::json removals = nlohmann::json::array();
  for (const auto& entry : entries_) {
    renames.push_back({journal_path(dir, entry->temporary), journal_path(dir, entry->destination)});
  }
  std::vector<fs::path> stale;
  for (const fs::path& path : stale_) {
    bool replaced = false;
    for (const auto& entry : entries_) replaced = replaced || entry->destination == path;
    if (replaced) continue;
    stale.push_back(path);
    removals.push_back(journal_path(dir, path));
  }
  const nlohmann::json journal = {{"version", 1}, {"renames", renames}, {"removals", removals}};

  const DeferredSignals deferred;  // from the journal to its removal, in one piece
  write_file_atomically(dir / kCommitJournal, journal.dump() + "\n");
  commit_step_done();
  // The last file's older version goes first: a reader then finds no last file rather
  // than an older one beside new files.
  remove_entry(entries_.back()->destination);
  commit_step_done();
  for (const auto& entry : entries_) {
    if (entry == entries_.back()) continue;
    remove_entry(entry->destination);
    commit_step_done();
  }
  for (const fs::path& path : stale) {
    remove_entry(path);
    commit_step_done();
  }
  for (const auto& entry : entries_) {
    if (entry->file) {
      entry->file->publish();
    } else {
      std::error_code error;
      fs::rename(entry->temporary, entry->destination, error);
      if (error) {
        throw std::runtime_error(entry->destination.string() + ": cannot rename " +
                                 entry->temporary.string() + " into place: " + error.message());
      }
      entry->on_signal->release();
      entry->on_signal.reset();
    }
    commit_step_done();
  }
  remove_entry(dir / kCommitJournal);
  entries_.clear();
  stale_.clear();
}

bool process_alive(pid_t pid) { return ::kill(pid, 0) == 0 || errno == EPERM; }

void commit_step_done() {
  static std::atomic<int> made{0};                   // steps counted while a fault is asked for
  const std::pair<int, int> fault = commit_fault();  // read each time: a test sets it late
  if (fault.second != 0 && ++made == fault.first) ::raise(fault.second);
}

bool complete_interrupted_commit(const fs::path& dir) {
  const fs::path file = dir / kCommitJournal;
  const std::string found = file_kind_at(file);
  if (found == "nothing") return false;
  if (found != "a regular file") {
    throw BadInput(file.string() + ": expected a commit journal (a regular file), found " + found);
  }
  const JsonInput input(file.string());
  const nlohmann::json journal =
      parse_json(read_regular_file(file.string(), kJournalBytes, "a commit journal"), input, 8);
  static constexpr std::string_view kKeys[] = {"version", "renames", "removals"};
  const JsonObject top(input, journal, "", kKeys);
  top.integer("version", 1, 1);
  // Everything is checked before anything moves.
  std::vector<std::pair<fs::path, fs::path>> renames;
  const nlohmann::json& listed = top.array("renames", kJournalEntries);
  for (std::size_t k = 0; k < listed.size(); ++k) {
    const std::string where = "/renames/" + std::to_string(k);
    const nlohmann::json& pair = input.array(listed[k], where, 2);
    if (pair.size() != 2) input.fail(where, "[temporary, destination]", describe_json(pair));
    fs::path from = checked_path(input, dir, pair[0], where + "/0");
    fs::path to = checked_path(input, dir, pair[1], where + "/1");
    if (from.parent_path() != to.parent_path() ||
        !from.filename().string().starts_with(to.filename().string() + ".tmp-") ||
        temporary_pid(from.filename().string()) == 0) {
      input.fail(where, "a temporary (NAME.tmp-PID) and the NAME it becomes", describe_json(pair));
    }
    renames.emplace_back(std::move(from), std::move(to));
  }
  std::vector<fs::path> removals;
  const nlohmann::json& stale = top.array("removals", kJournalEntries);
  for (std::size_t k = 0; k < stale.size(); ++k) {
    removals.push_back(checked_path(input, dir, stale[k], "/removals/" + std::to_string(k)));
  }
  // A rename whose temporary is gone was made.
  for (const fs::path& path : removals) remove_entry(path);
  for (const auto& [from, to] : renames) {
    if (file_kind_at(from) == "nothing") continue;
    remove_entry(to);
    std::error_code error;
    fs::rename(from, to, error);
    if (error) {
      throw std::runtime_error(to.string() +
                               ": cannot complete the interrupted commit: " + error.message());
    }
  }
  remove_entry(file);
  return true;
}

void remove_stale_temporaries(const fs::path& dir) {
  std::vector<fs::path> stale;
  std::error_code error;
  fs::recursive_directory_iterator it(dir, error), end;
  for (; !error && it != end; it.increment(error)) {
    const pid_t pid = temporary_pid(it->path().filename().string());
    const bool dead = pid > 0 && pid != ::getpid() && !process_alive(pid);
    if (dead) stale.push_back(it->path());
    if (dead || it.depth() >= kStaleDepth) it.disable_recursion_pending();
  }
  for (const fs::path& path : stale) {
    std::error_code ignored;
    if (fs::is_directory(fs::symlink_status(path, ignored))) {
      fs::remove_all(path, ignored);
    } else {
      fs::remove(path, ignored);
    }
  }
}

}  // namespace clothcmp
