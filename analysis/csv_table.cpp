#include "analysis/csv_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <unordered_set>

namespace fiberdem {
namespace {

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const std::size_t comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

bool parse_double(std::string_view s, double& value) {
  if (s.size() > 1 && s.front() == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && end == s.data() + s.size();
}

}  // namespace

CsvTable CsvTable::read(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open CSV file", file.string()));
  return parse(in, file.string());
}

CsvTable CsvTable::parse(std::istream& in, const std::string& file_name) {
  CsvTable table;
  table.file_ = file_name;

  std::string line;
  std::size_t line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = trim(line);
    if (text.empty()) continue;
    if (!have_header) {
      if (text.front() == '#') continue;
      std::unordered_set<std::string_view> seen;  // duplicates in O(n), not O(n^2)
      for (const std::string_view name : split(text)) {
        if (name.empty()) {
          throw std::runtime_error(fmt::format("{}:{}: empty column name in the header (column {})",
                                               table.file_, line_no, table.names_.size() + 1));
        }
        if (!seen.insert(name).second) {
          throw std::runtime_error(
              fmt::format("{}:{}: duplicate column name '{}'", table.file_, line_no, name));
        }
        table.names_.emplace_back(name);
      }
      table.columns_.resize(table.names_.size());
      have_header = true;
      continue;
    }
    const std::vector<std::string_view> fields = split(text);
    if (fields.size() != table.names_.size()) {
      throw std::runtime_error(fmt::format("{}:{}: {} fields, but the header has {} columns",
                                           table.file_, line_no, fields.size(),
                                           table.names_.size()));
    }
    for (std::size_t j = 0; j < fields.size(); ++j) {
      double value = 0;
      if (!parse_double(fields[j], value)) {
        throw std::runtime_error(fmt::format("{}:{}: column {} ('{}'): malformed number '{}'",
                                             table.file_, line_no, j + 1, table.names_[j],
                                             fields[j]));
      }
      table.columns_[j].push_back(value);
    }
  }
  if (in.bad()) throw std::runtime_error(fmt::format("{}: read error", table.file_));
  if (!have_header) {
    throw std::runtime_error(
        fmt::format("{}: no header line (the file is empty or all comments)", table.file_));
  }
  return table;
}

bool CsvTable::has_column(std::string_view name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

const std::vector<double>& CsvTable::column(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) {
    throw std::runtime_error(
        fmt::format("{}: no column '{}' (available: {})", file_, name, fmt::join(names_, ", ")));
  }
  return columns_[static_cast<std::size_t>(it - names_.begin())];
}

}  // namespace fiberdem
