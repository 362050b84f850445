#pragma once
/// Small file helpers: results, records and checkpoints are replaced atomically (write, then
/// rename), and records are read back tolerantly (a missing or half-written file reads as null).

#include <fmt/format.h>

#include <filesystem>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

namespace fiberdem {

/// Writes text to <file>.tmp and renames it over file; throws std::runtime_error naming the
/// file and the reason when the write fails (disk full, no permission); file is then untouched.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

/// A text file composed in memory and written by close() through write_file_atomically: a failed
/// write (disk full) throws a clear std::runtime_error from close(), never from a destructor, and
/// leaves no half-written file. Nothing is written without close().
class TextFile {
 public:
  explicit TextFile(std::filesystem::path file) : file_(std::move(file)) {}
  template <class... Args>
  void print(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(buffer_), format, std::forward<Args>(args)...);
  }
  void close() { write_file_atomically(file_, fmt::to_string(buffer_)); }

 private:
  std::filesystem::path file_;
  fmt::memory_buffer buffer_;
};

/// The file's JSON, or null when it is missing or not JSON.
nlohmann::json read_json_or_null(const std::filesystem::path& file);

}  // namespace fiberdem
