// libFuzzer target (issue 7): the dataset.yaml parser on arbitrary bytes.
//
// The parser's promise: a Dataset, or DatasetError with a message naming the file (and line and
// key where there is one). Any other exception, a crash or a sanitizer report is a finding.
// A parsed dataset is written back and parsed again: the writer must produce what the reader
// accepts (the round trip the `simulate` and regression tools rely on).
#include <gantrycal/pipeline/dataset.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::filesystem::path file = "/fuzz/dataset/dataset.yaml";
  gantrycal::pipeline::Dataset dataset;
  try {
    dataset = gantrycal::pipeline::parseDataset(text, file);
  } catch (const gantrycal::pipeline::DatasetError&) {
    return 0;  // the expected answer to bad bytes
  }
  // Round trip: what saveDataset writes, parseDataset reads back to the same captures.
  static const std::filesystem::path out = [] {
    std::error_code ec;
    std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    if (ec) dir = ".";
    return dir / ("gantrycal_fuzz_dataset_" + std::to_string(::getpid()) + ".yaml");
  }();
  try {
    gantrycal::pipeline::saveDataset(dataset, out);
    std::ifstream in(out, std::ios::binary);
    std::stringstream again;
    again << in.rdbuf();
    const auto reread = gantrycal::pipeline::parseDataset(again.str(), file);
    if (reread.captures.size() != dataset.captures.size()) {
      std::fprintf(stderr, "round trip changed the number of captures\n");
      std::abort();
    }
  } catch (const gantrycal::pipeline::DatasetError& e) {
    std::fprintf(stderr, "a parsed dataset did not survive saveDataset + parseDataset: %s\n", e.what());
    std::abort();
  }
  return 0;
}
