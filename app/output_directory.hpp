#pragma once
/// Writes a run's files so that a failure never overwrites good results: everything goes to
/// `<dir>.partial/`; on success it replaces `<dir>/` in one rename, on failure it is moved to
/// `<dir>.failed/` (with the error and a checkpoint) and `<dir>/` is left as it was.

#include <filesystem>
#include <string>

namespace fiberdem {

class OutputDirectory {
 public:
  /// Clears and creates the staging folder; throws std::runtime_error naming it and the reason
  /// (no permission, read-only file system).
  explicit OutputDirectory(std::filesystem::path dir);
  /// Folder to write into now (the staging folder).
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_path() const { return dir_; }
  std::filesystem::path failed_path() const;
  /// Moves the staging folder into place (and removes `<dir>.failed/` and `<dir>.restart/`).
  void commit();
  /// Moves the staging folder to `<dir>.failed/`; returns that path.
  std::filesystem::path abandon();

 private:
  std::filesystem::path dir_, staging_;
};

}  // namespace fiberdem
