#pragma once
// The commit a new baseline records (`regress --update`): HEAD of the git work tree holding
// the baselines, and whether tracked files differ from it. The repository is untrusted
// (a clone someone sent): git runs with no hook, no fsmonitor and no pager, and only reads
// refs and objects; the work tree's files are read here, so none goes through a filter the
// repository configures (docs/regress.md).
#include <filesystem>

#include "compare/regress/baseline.h"

namespace clothcmp {

// The commit and dirty flag of the work tree holding `dir` (or its nearest existing
// ancestor). Dirty: a tracked file (or link) whose bytes differ from HEAD's blob, compared
// as they are (so a repository whose filters convert files on checkout reads as dirty),
// or one missing, not a regular file, or over 256 MiB. Throws BadInput when there is no
// git, no work tree or no commit.
Provenance work_tree_commit(const std::filesystem::path& dir);

}  // namespace clothcmp
