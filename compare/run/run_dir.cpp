// summary.json written and read back (compare/run/run_dir.h). Reading goes through
// core/json_input.h: every access checks the type first, so no nlohmann exception is
// expected; one that escapes anyway is still bad input naming the file.
#include "compare/run/run_dir.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cstring>
#include <system_error>

#include "compare/run/output_dir.h"
#include "compare/run/run.h"
#include "core/bounded_file.h"
#include "core/file_set.h"
#include "core/json_input.h"
#include "core/text.h"

namespace clothcmp {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Each key's name in the file and what a message says it holds, in SummaryKey's order.
struct KeyText {
  std::string_view name;
  std::string_view expected;
};
constexpr std::array<KeyText, kSummaryKeyCount> kKeys{{
    {"scene", "a string"},
    {"label", "a string"},
    {"solver", "a string"},
    {"spec", "a string"},
    {"scene_overrides", "an object"},
    {"settings", "an object"},
    {"counters", "an object"},
    {"vertices", "an integer >= 0"},
    {"frames_stored", "an integer >= 0"},
    {"steps", "an integer >= 0"},
    {"simulated_seconds", "a number >= 0"},
    {"wall_seconds", "a number >= 0"},
    {"microseconds_per_step", "a number >= 0"},
    {"status", "one of \"ok\", \"failed\""},
    {"forensics", "an object or null"},
    {"states_file", "an object or null"},
}};

constexpr std::size_t index_of(SummaryKey key) { return static_cast<std::size_t>(key); }
static_assert(index_of(SummaryKey::states_file) + 1 == kSummaryKeyCount, "a key without its text");
const KeyText& text_of(SummaryKey key) { return kKeys[index_of(key)]; }
std::string pointer_of(SummaryKey key) { return "/" + std::string(text_of(key).name); }

// ---- the keys, each checked when present ----

// The value of `key` in the file, recorded as held; null when it is not there.
const json* found(const JsonObject& top, SummaryKey key, RunSummary& out) {
  const json* value = top.find(text_of(key).name);
  if (value != nullptr) out.keys.set(index_of(key));
  return value;
}

void read_fields(const JsonObject& top, RunSummary& out) {
  const JsonInput& input = top.input();
  // The scene is a path to open, kept as written; its messages escape it (one_line).
  if (const json* value = found(top, SummaryKey::scene, out)) {
    out.scene = input.text(*value, pointer_of(SummaryKey::scene));
  }
  const std::pair<SummaryKey, std::string*> texts[] = {{SummaryKey::label, &out.label},
                                                       {SummaryKey::solver, &out.solver},
                                                       {SummaryKey::spec, &out.spec}};
  for (const auto& [key, text] : texts) {
    if (const json* value = found(top, key, out)) {
      *text = printable(input.text(*value, pointer_of(key)));
    }
  }
  const std::pair<SummaryKey, json*> objects[] = {
      {SummaryKey::scene_overrides, &out.scene_overrides},
      {SummaryKey::settings, &out.settings},
      {SummaryKey::counters, &out.counters}};
  for (const auto& [key, object] : objects) {
    if (const json* value = found(top, key, out)) {
      input.object(*value, pointer_of(key));
      *object = *value;
    }
  }
  const std::pair<SummaryKey, std::int64_t*> counts[] = {
      {SummaryKey::vertices, &out.vertices},
      {SummaryKey::frames_stored, &out.frames_stored},
      {SummaryKey::steps, &out.steps}};
  for (const auto& [key, count] : counts) {
    if (const json* value = found(top, key, out)) {
      const long long most = key == SummaryKey::vertices ? INT_MAX : LLONG_MAX;
      *count = input.integer(*value, pointer_of(key), 0, most);
    }
  }
  const std::pair<SummaryKey, double*> numbers[] = {
      {SummaryKey::simulated_seconds, &out.simulated_seconds},
      {SummaryKey::wall_seconds, &out.wall_seconds},
      {SummaryKey::microseconds_per_step, &out.microseconds_per_step}};
  for (const auto& [key, number] : numbers) {
    if (const json* value = found(top, key, out)) {
      *number = input.number(*value, pointer_of(key), NumberRange::at_least(0.0));
    }
  }
}

// "status" and "failure" (as failure_json of compare/run/run.h writes it): an object for a
// run that failed, null (or nothing) for one that is ok.
void read_status(const JsonObject& top, RunSummary& out) {
  const json* status = found(top, SummaryKey::status, out);
  if (status == nullptr) return;
  const JsonInput& input = top.input();
  static constexpr std::string_view kStatuses[] = {"ok", "failed"};
  const bool failed = input.choice(*status, "/status", kStatuses) == 1;
  if (!failed) {
    const json* failure = top.find("failure");
    if (failure != nullptr && !failure->is_null()) {
      input.fail("/failure", "null for a run whose status is \"ok\"", describe_json(*failure));
    }
    return;
  }
  const JsonObject failure = top.object("failure");
  Failure& f = out.failure;
  f.failed = true;
  f.time = failure.number("time", NumberRange::any());
  f.step = failure.integer("step", -1, LLONG_MAX);
  f.vertex = static_cast<int>(failure.integer("vertex", -1, INT_MAX));
  f.rule = printable(failure.text("rule"));
  f.reason = printable(failure.text("reason"));
  f.value = failure.number_or_null("value");  // null: not finite
  f.bound = failure.number_or_null("bound");
}

// A file name inside the run directory: no directory part, no "." or "..".
bool plain_file_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\0') == std::string::npos;
}

void read_forensics_entry(const JsonObject& top, RunSummary& out) {
  const json* value = found(top, SummaryKey::forensics, out);
  if (value == nullptr || value->is_null()) return;
  const JsonInput& input = top.input();
  if (!value->is_object()) input.fail("/forensics", "an object or null", describe_json(*value));
  const JsonObject forensics(input, *value, "/forensics");
  SavedForensics saved;
  saved.file = forensics.text("file");
  if (!plain_file_name(saved.file)) {
    input.fail("/forensics/file", "a file name in the run directory",
               describe_json(*forensics.find("file")));
  }
  saved.states = forensics.integer("states", 1, INT32_MAX);
  out.forensics = std::move(saved);
}

void read_states_file(const JsonObject& top, RunSummary& out) {
  const json* value = found(top, SummaryKey::states_file, out);
  if (value == nullptr || value->is_null()) return;
  const JsonInput& input = top.input();
  if (!value->is_object()) input.fail("/states_file", "an object or null", describe_json(*value));
  const JsonObject states(input, *value, "/states_file");
  StatesIdentity identity;
  identity.bytes = static_cast<std::uint64_t>(states.integer("bytes", 24, LLONG_MAX));
  identity.crc32 = static_cast<std::uint32_t>(states.integer("crc32", 0, UINT32_MAX));
  out.states_file = identity;
}

// "FILE: WHAT", one line.
[[noreturn]] void refuse(const fs::path& file, const std::string& what) {
  throw BadInput(one_line(file.string() + ": " + what));
}

// The scene's vertices, checked first: a header of more is refused before a record is read.
void check_scene_vertices(const fs::path& states, const StatesHeader& header, int vertex_count) {
  if (header.vertices != static_cast<std::uint32_t>(vertex_count)) {
    refuse(states, "its header declares " + std::to_string(header.vertices) +
                       " vertices, but the scene has " + std::to_string(vertex_count) +
                       " vertices");
  }
}

}  // namespace

bool RunSummary::has(SummaryKey key) const { return keys.test(index_of(key)); }

void RunSummary::add(std::initializer_list<SummaryKey> added) {
  for (const SummaryKey key : added) keys.set(index_of(key));
}

void RunSummary::require(std::initializer_list<SummaryKey> needed) const {
  for (const SummaryKey key : needed) {
    if (!has(key)) JsonInput(file).missing(pointer_of(key), text_of(key).expected);
  }
}

void RunSummary::check_failure_vertex(int vertex_count) const {
  if (failure.failed && failure.vertex >= vertex_count) {
    fail("/failure/vertex", "a vertex index below " + std::to_string(vertex_count) + ", or -1",
         std::to_string(failure.vertex));
  }
}

StatesChecks RunSummary::states_checks(const fs::path& states, int vertex_count) const {
  StatesChecks checks;
  checks.header = [this, states, vertex_count](const StatesHeader& header) {
    check_scene_vertices(states, header, vertex_count);
    if (has(SummaryKey::vertices) && header.vertices != static_cast<std::uint64_t>(vertices)) {
      refuse(states, std::to_string(header.vertices) + " vertices, but " + file +
                         " says /vertices " + std::to_string(vertices) +
                         ": the two files are not of the same run");
    }
    if (header.frames == 0) {
      refuse(states, "no frames (its header says 0); expected at least the initial state");
    }
    if (has(SummaryKey::frames_stored) &&
        header.frames != static_cast<std::uint64_t>(frames_stored)) {
      const bool short_states = header.frames < static_cast<std::uint64_t>(frames_stored);
      refuse(states, "holds " + std::to_string(header.frames) + " frames, but " + file +
                         " says /frames_stored " + std::to_string(frames_stored) + ": " +
                         (short_states ? "states.bin is short (cut off, or of another run)"
                                       : "the summary is short (of another run)"));
    }
    if (states_file && header.bytes != states_file->bytes) {
      refuse(states, std::to_string(header.bytes) + " bytes, but " + file +
                         " says /states_file/bytes " + std::to_string(states_file->bytes) +
                         ": the two files are not of the same run");
    }
  };
  checks.identity = [this, states](const StatesIdentity& identity) {
    if (states_file && identity.crc32 != states_file->crc32) {
      refuse(states, "CRC-32 " + std::to_string(identity.crc32) + ", but " + file +
                         " says /states_file/crc32 " + std::to_string(states_file->crc32) +
                         ": the two files are not of the same run");
    }
  };
  return checks;
}

void RunSummary::check_states_end(const fs::path& states, double last_time) const {
  if (!has(SummaryKey::simulated_seconds) || last_time == simulated_seconds) return;
  const bool short_states = last_time < simulated_seconds;
  refuse(states, format_text("its last frame is at t = %.6g s, but ", last_time) + file +
                     format_text(" says /simulated_seconds %.6g: ", simulated_seconds) +
                     (short_states ? "states.bin is short (cut off, or of another run)"
                                   : "the summary is short (of another run)"));
}

StatesChecks RunSummary::forensics_checks(const fs::path& states, int vertex_count) const {
  StatesChecks checks;
  const std::int64_t expected = forensics ? forensics->states : -1;
  checks.header = [this, states, vertex_count, expected](const StatesHeader& header) {
    check_scene_vertices(states, header, vertex_count);
    if (expected >= 0 && header.frames != static_cast<std::uint64_t>(expected)) {
      refuse(states, "holds " + std::to_string(header.frames) + " states, but " + file +
                         " says /forensics/states " + std::to_string(expected) +
                         ": the two files are not of the same run");
    }
  };
  return checks;
}

void RunSummary::fail(std::string_view pointer, std::string_view expected,
                      std::string_view got) const {
  JsonInput(file).fail(pointer, expected, got);
}

// A commit of `run_dir` that a SIGKILL cut short is finished before the directory is read,
// under its lock (which finishes it), so that a reader finds the new run whole.
void finish_interrupted_commit(const fs::path& run_dir) {
  std::error_code error;
  if (!fs::exists(fs::symlink_status(run_dir / kCommitJournal, error))) return;
  try {
    const OutputLock lock(run_dir);
  } catch (const BadInput&) {
    throw;
  } catch (const std::exception& e) {
    throw BadInput(one_line(run_dir.string() + ": its last commit was cut short (" +
                            std::string(kCommitJournal) +
                            ") and cannot be finished here: " + e.what()));
  }
}

RunSummary read_run_summary(const fs::path& run_dir) {
  finish_interrupted_commit(run_dir);
  RunSummary out;
  out.file = (run_dir / "summary.json").string();
  const std::string text = read_regular_file(out.file, kMaxSummaryBytes, "a run summary");
  const JsonInput input(out.file);
  try {
    const json document = parse_json(text, input, kMaxSummaryNesting);
    const JsonObject top(input, document, "");
    read_fields(top, out);
    read_status(top, out);
    read_forensics_entry(top, out);
    read_states_file(top, out);
  } catch (const json::exception& error) {
    input.fail("/", "a run summary the reader can read",
               "an internal JSON error: " + std::string(error.what()));
  }
  return out;
}

std::string summary_text(const RunSummary& summary, const json& unread) {
  json out = unread.is_null() ? json::object() : unread;
  const auto put = [&](SummaryKey key, json value) {
    if (summary.has(key)) out[std::string(text_of(key).name)] = std::move(value);
  };
  put(SummaryKey::scene, summary.scene);
  put(SummaryKey::label, summary.label);
  put(SummaryKey::solver, summary.solver);
  put(SummaryKey::spec, summary.spec);
  put(SummaryKey::scene_overrides, summary.scene_overrides);
  put(SummaryKey::settings, summary.settings);
  put(SummaryKey::counters, summary.counters);
  put(SummaryKey::vertices, summary.vertices);
  put(SummaryKey::frames_stored, summary.frames_stored);
  put(SummaryKey::steps, summary.steps);
  put(SummaryKey::simulated_seconds, summary.simulated_seconds);
  put(SummaryKey::wall_seconds, summary.wall_seconds);
  put(SummaryKey::microseconds_per_step, summary.microseconds_per_step);
  put(SummaryKey::status, summary.failure.failed ? "failed" : "ok");
  if (summary.has(SummaryKey::status)) out["failure"] = failure_json(summary.failure);
  const std::optional<SavedForensics>& forensics = summary.forensics;
  put(SummaryKey::forensics,
      forensics ? json{{"file", forensics->file}, {"states", forensics->states}, {"index", "step"}}
                : json(nullptr));
  const std::optional<StatesIdentity>& states = summary.states_file;
  put(SummaryKey::states_file,
      states ? json{{"bytes", states->bytes}, {"crc32", states->crc32}} : json(nullptr));
  return out.dump(2) + "\n";
}

std::vector<RunDirectory> read_run_directories(const fs::path& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error))
    throw BadInput(one_line(dir.string() + ": expected a run directory"));
  if (fs::exists(dir / "summary.json", error)) return {{dir, read_run_summary(dir)}};
  std::vector<fs::path> children;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
    std::error_code ignored;
    if (it->is_directory(ignored) && fs::exists(it->path() / "summary.json", ignored)) {
      children.push_back(it->path());
    }
  }
  if (error) throw BadInput(one_line(dir.string() + ": cannot list: " + error.message()));
  if (children.empty()) {
    throw BadInput(one_line(dir.string() + ": expected run directories (with summary.json)"));
  }
  std::sort(children.begin(), children.end());
  std::vector<RunDirectory> found;
  for (const fs::path& child : children) found.push_back({child, read_run_summary(child)});
  return found;
}

}  // namespace clothcmp
