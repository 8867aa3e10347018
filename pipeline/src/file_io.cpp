#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/filters/file_kind.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <unistd.h>

namespace gantrycal::pipeline {
namespace fs = std::filesystem;

namespace {

/// Writes `content` to a new temporary file beside `file` and returns its path.
fs::path writeTemporary(const fs::path& file, std::string_view content) {
  const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
  std::random_device rd;
  const fs::path tmp = dir / ("." + file.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                              "-" + std::to_string(rd()));
  std::FILE* out = std::fopen(tmp.c_str(), "wb");
  if (!out) {
    throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno) +
                             " (check that the folder exists and is writable)");
  }
  const bool written = std::fwrite(content.data(), 1, content.size(), out) == content.size();
  const bool flushed = std::fflush(out) == 0 && ::fsync(::fileno(out)) == 0;
  const bool closed = std::fclose(out) == 0;
  if (!written || !flushed || !closed) {
    const std::string why = std::strerror(errno);
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + file.string() + ": " + why);
  }
  if (content.rfind("#!", 0) == 0) {
    // A script (export-tf2.sh): runnable by whoever may read it, as the umask left it readable.
    std::error_code ec;
    const fs::perms p = fs::status(tmp, ec).permissions();
    fs::perms exec = fs::perms::none;
    if ((p & fs::perms::owner_read) != fs::perms::none) exec |= fs::perms::owner_exec;
    if ((p & fs::perms::group_read) != fs::perms::none) exec |= fs::perms::group_exec;
    if ((p & fs::perms::others_read) != fs::perms::none) exec |= fs::perms::others_exec;
    if (!ec) fs::permissions(tmp, exec, fs::perm_options::add, ec);
  }
  return tmp;
}

}  // namespace

void writeFilesAtomically(const std::vector<std::pair<fs::path, std::string>>& files) {
  // All or nothing: every file is first written beside its target; then each existing target
  // gets a second name (hard link) and the new file is renamed over it, one atomic step per file.
  // Should any step fail, the steps done so far are undone from those second names, so the
  // earlier files (an earlier calibration.yaml above all) are left exactly as they were.
  for (const auto& [file, content] : files) {
    std::error_code ec;
    const auto status = fs::symlink_status(file, ec);
    if (fs::exists(status) && !fs::is_regular_file(status) && !fs::is_symlink(status)) {
      throw std::runtime_error("cannot write " + file.string() + ": something that is not a file (" +
                               (fs::is_directory(status) ? "a folder" : "a special file") +
                               ") has that name; remove it or choose another output folder");
    }
  }
  std::vector<fs::path> temporaries;
  auto discard = [&]() {
    std::error_code ignored;
    for (const auto& t : temporaries) fs::remove(t, ignored);
  };
  try {
    for (const auto& [file, content] : files) temporaries.push_back(writeTemporary(file, content));
  } catch (...) {
    discard();
    throw;
  }
  struct Done {
    fs::path target;
    fs::path backup;  // empty when the target did not exist
  };
  std::vector<Done> done;
  auto rollback = [&]() {
    std::error_code ignored;
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      if (it->backup.empty()) {
        fs::remove(it->target, ignored);
      } else {
        fs::rename(it->backup, it->target, ignored);
      }
    }
    discard();
  };
  for (std::size_t i = 0; i < files.size(); ++i) {
    const fs::path& target = files[i].first;
    std::error_code ec;
    Done step{target, {}};
    if (fs::exists(fs::symlink_status(target, ec))) {
      // A second name for the old file (a copy where hard links are not possible): the target
      // itself stays in place until the rename below replaces it in one step.
      step.backup = temporaries[i].string() + ".old";
      fs::create_hard_link(target, step.backup, ec);
      if (ec) {
        ec.clear();
        fs::copy_file(target, step.backup, ec);
      }
      if (ec) {
        rollback();
        throw std::runtime_error("cannot replace " + target.string() + ": " + ec.message() + "; nothing was changed");
      }
    }
    fs::rename(temporaries[i], target, ec);
    if (ec) {
      if (!step.backup.empty()) {
        std::error_code ignored;
        fs::remove(step.backup, ignored);
      }
      rollback();
      throw std::runtime_error("cannot write " + target.string() + ": " + ec.message() + "; nothing was changed");
    }
    done.push_back(step);
  }
  std::error_code ignored;
  for (const auto& d : done) {
    if (!d.backup.empty()) fs::remove(d.backup, ignored);
  }
}

void writeFileAtomically(const fs::path& file, std::string_view content) {
  const fs::path tmp = writeTemporary(file, content);
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
  }
}

std::string readFile(const fs::path& file) {
  std::error_code ec;
  if (const std::string kind = filters::notAFileProblem(file); !kind.empty()) {
    throw std::runtime_error("cannot read " + file.string() + ": " + kind);  // a FIFO would block the open
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string() + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + file.string());
  return text.str();
}

}  // namespace gantrycal::pipeline
