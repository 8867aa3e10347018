#include <gantrycal/pipeline/file_io.h>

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
  return tmp;
}

}  // namespace

void writeFilesAtomically(const std::vector<std::pair<fs::path, std::string>>& files) {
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
  for (std::size_t i = 0; i < files.size(); ++i) {
    std::error_code ec;
    fs::rename(temporaries[i], files[i].first, ec);
    if (ec) {
      discard();
      throw std::runtime_error("cannot write " + files[i].first.string() + ": " + ec.message());
    }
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
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file.string() + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + file.string());
  return text.str();
}

}  // namespace gantrycal::pipeline
