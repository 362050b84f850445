#pragma once
/// Small file helpers of the sweep: its records and tables are replaced atomically, and read
/// back tolerantly (a missing or half-written file reads as null).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace fiberdem {

/// Writes text to <file>.tmp and renames it over file; throws std::runtime_error naming the
/// file when the write fails (disk full, no permission).
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

/// The file's JSON, or null when it is missing or not JSON.
nlohmann::json read_json_or_null(const std::filesystem::path& file);

}  // namespace fiberdem
