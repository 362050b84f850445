#include "app/json_files.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace fiberdem {

namespace fs = std::filesystem;

void write_file_atomically(const fs::path& file, const std::string& text) {
  std::error_code ec;
  if (!file.parent_path().empty()) fs::create_directories(file.parent_path(), ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("cannot create the folder {}: {}", file.parent_path().string(), ec.message()));
  const fs::path tmp = file.string() + ".tmp";
  bool written = false;
  errno = 0;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (out) {
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      out.flush();
      written = static_cast<bool>(out);
    }
  }
  if (!written) {
    const int err = errno ? errno : EIO;
    fs::remove(tmp, ec);
    throw std::runtime_error(
        fmt::format("cannot write {}: {}", file.string(), std::generic_category().message(err)));
  }
  fs::rename(tmp, file, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw std::runtime_error(fmt::format("cannot replace {}: {}", file.string(), why));
  }
}

nlohmann::json read_json_or_null(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

}  // namespace fiberdem
