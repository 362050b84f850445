#include "output_directory.hpp"

#include <fmt/format.h>
#include <stdexcept>
#include <system_error>

namespace fs = std::filesystem;

namespace fiberdem {

namespace {
fs::path sibling(const fs::path& dir, const std::string& suffix) {
  fs::path d = dir;
  if (!d.has_filename()) d = d.parent_path();  // "out/" -> "out"
  return d.parent_path() / (d.filename().string() + suffix);
}
}  // namespace

OutputDirectory::OutputDirectory(fs::path dir) : dir_(std::move(dir)) {
  if (!dir_.has_filename()) dir_ = dir_.parent_path();
  staging_ = sibling(dir_, ".partial");
  std::error_code ec;
  fs::remove_all(staging_, ec);
  if (!ec) fs::create_directories(staging_, ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("cannot create the staging folder {}: {}", staging_.string(), ec.message()));
}

fs::path OutputDirectory::failed_path() const {
  return sibling(dir_, ".failed");
}

void OutputDirectory::commit() {
  const fs::path old = sibling(dir_, ".old");
  fs::remove_all(old);
  if (fs::exists(dir_)) fs::rename(dir_, old);
  fs::rename(staging_, dir_);
  fs::remove_all(old);
  fs::remove_all(failed_path());
  fs::remove_all(sibling(dir_, ".restart"));  // a killed run's folder a restart continued from
}

fs::path OutputDirectory::abandon() {
  const fs::path failed = failed_path();
  fs::remove_all(failed);
  fs::rename(staging_, failed);
  return failed;
}

}  // namespace fiberdem
