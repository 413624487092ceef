#pragma once
// A directory's files replaced together, so that no interruption leaves older and newer
// files mixed there.
//
// Each file of a set is written under a temporary name beside its destination
// ("NAME.tmp-PID"). commit() first writes a journal, DIR/.clothcmp-commit (DIR the
// directory of the last file added), naming every rename and removal the commit makes;
// then, with SIGINT, SIGTERM and SIGHUP held until it is done, it removes the older
// version of every file the set writes (the last file's first) and the older files named
// by remove_on_commit(), renames the new files into place in the order they were added,
// the last one last, and removes the journal. So a reader that finds the last file (a
// run's summary.json) finds every other file of the same commit, and no older one.
//
// A commit cut short by SIGKILL or a crash leaves the journal and the temporaries it
// names; complete_interrupted_commit(), called by every command that takes the
// directory's lock, finishes it. Before the journal is written nothing in place changes;
// a set destroyed uncommitted (a write failed) removes its temporaries and leaves the
// older files as they were.
//
// docs/run-files.md describes the journal; docs/hardening.md how it is tested.
#include <sys/types.h>

#include <filesystem>
#include <memory>
#include <string_view>
#include <vector>

#include "core/run_files.h"

namespace clothcmp {

class FileSet {
 public:
  FileSet();
  ~FileSet();
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;

  // A new file of the set, to be written by the caller.
  AtomicFile& add(const std::filesystem::path& path);
  // A new file holding `bytes`, written and closed now.
  void add(const std::filesystem::path& path, std::string_view bytes);
  // A new file another program writes (ffmpeg): the temporary name it is to write, renamed
  // to `path` by commit(), which refuses it if it is not there as a regular file.
  std::filesystem::path add_written_elsewhere(const std::filesystem::path& path);
  // A new directory (a folder of frames): created now, empty, under a temporary name,
  // which is returned for the caller to fill. commit() removes the older directory at
  // `path` with everything in it and renames this one there.
  std::filesystem::path add_directory(const std::filesystem::path& path);
  // Forgets the new file or directory for `path`, removing its temporary.
  void drop(const std::filesystem::path& path);
  // Whether the set writes `path`.
  bool writes(const std::filesystem::path& path) const;
  // An older file to remove on commit() unless the set writes it.
  void remove_on_commit(const std::filesystem::path& path);
  void commit();

 private:
  struct Entry;
  Entry& add_entry(const std::filesystem::path& path, std::string_view allowed);
  std::vector<std::unique_ptr<Entry>> entries_;
  std::vector<std::filesystem::path> stale_;
};

// The journal's name, in the directory it commits.
inline constexpr std::string_view kCommitJournal = ".clothcmp-commit";

// Whether a process `pid` runs (one of another user's included): what the leftovers of a
// process that does not are told by.
bool process_alive(pid_t pid);

// A test's fault injection (docs/hardening.md): counts one step of a commit (a journal
// written, a removal or a rename done, a directory swapped in) and, with
// CLOTHCMP_FAULT_COMMIT_STEP=N:SIGNAL in the environment (SIGNAL one of KILL, INT, TERM,
// HUP), raises SIGNAL when the process has made N steps.
void commit_step_done();

// Finishes the commit of `dir` that its journal records, if one was cut short; true when
// there was one. A journal that is not one this tool writes (a link, a path outside
// `dir`, a name that is not a temporary's) is refused with BadInput naming it, and
// nothing is moved. Call it holding the directory's lock.
bool complete_interrupted_commit(const std::filesystem::path& dir);

// Removes what a process that no longer runs left in `dir` and in its subdirectories (one
// level down, where a run writes obj/): temporaries named NAME.tmp-PID, files and
// directories, whose PID is not alive. Links are removed, never followed. Call it holding
// the directory's lock, after complete_interrupted_commit().
void remove_stale_temporaries(const std::filesystem::path& dir);

}  // namespace clothcmp
