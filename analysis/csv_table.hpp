#pragma once
/// A numeric CSV file read into named columns of doubles (e.g. a run's timeseries.csv).
///
/// Format: optional blank lines and '#' comment lines, then one header line of comma-separated
/// column names, then rows of comma-separated numbers, one per header name. Whitespace around
/// names and numbers is ignored (so are '\r' line ends); blank lines are skipped anywhere; after
/// the header, '#' lines are not comments (they fail as malformed numbers). Numbers are parsed
/// with std::from_chars (an optional leading '+', "nan" and "inf" accepted).
///
/// Every error is a std::runtime_error whose message starts with the file name, and for a bad
/// row "file:line:"; a malformed number also names the column (1-based index and name).

#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace fiberdem {

class CsvTable {
 public:
  /// Reads the whole file; throws std::runtime_error (naming the file) if it cannot be opened,
  /// has no header, has empty or duplicate column names, a row with the wrong number of fields,
  /// or a malformed number.
  static CsvTable read(const std::filesystem::path& file);

  /// The same from a stream (e.g. an in-memory string); file_name stands for the file in messages
  /// and in file(). Throws std::runtime_error as read() does.
  static CsvTable parse(std::istream& in, const std::string& file_name);

  /// The values of one column, one per data row. Throws std::runtime_error naming the file, the
  /// missing column and the available ones.
  const std::vector<double>& column(std::string_view name) const;

  bool has_column(std::string_view name) const;
  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return columns_.empty() ? 0 : columns_.front().size(); }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;  ///< columns_[j][row], same order as names_
};

}  // namespace fiberdem
