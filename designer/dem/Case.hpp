#pragma once
// A LIGGGHTS case folder: a template from templates/ copied in unchanged, plus the files it
// includes, generated here: vars.in (every number, as `variable` lines with a comment saying
// what it is) and blocks such as materials.in. A template stays a valid LIGGGHTS script that
// a user can read and run by hand in the case folder.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace designer::dem {

class CaseWriter {
 public:
  /// `template_name` is a file of the templates folder, e.g. "compression.in".
  explicit CaseWriter(std::string template_name);

  /// `variable name equal value` (a number LIGGGHTS can compute with).
  CaseWriter& number(const std::string& name, double value, const std::string& comment);
  /// `variable name index v1 v2 ...`: one value per pass of a loop that ends with `next name`.
  CaseWriter& list(const std::string& name, const std::vector<double>& values, const std::string& comment);
  /// `variable name string text` (style names, file names, option words).
  CaseWriter& text(const std::string& name, const std::string& value, const std::string& comment);
  /// A generated file the template includes, e.g. materials.in.
  CaseWriter& block(const std::string& file_name, std::string content);
  /// Any other input file (meshes), copied into the case.
  CaseWriter& file(const std::string& file_name, const std::filesystem::path& source);
  /// A binary state the case starts from (another run's restart file), copied into the case.
  /// Only its name enters the fingerprint: the case names that run by its hash instead, since
  /// a restart file's bytes differ between machines for the same run.
  CaseWriter& state(const std::string& file_name, const std::filesystem::path& source);

  /// Everything that determines the run, as one text: the template, vars and blocks (and
  /// the names of copied files with their contents). Its hash names cached runs.
  [[nodiscard]] std::string fingerprint() const;

  /// Writes the case into `dir` (created); the input script is `dir/<template_name>`.
  void write(const std::filesystem::path& dir) const;

  [[nodiscard]] const std::string& input() const { return template_name_; }

 private:
  std::string template_name_;
  std::string template_text_;
  std::vector<std::string> vars_;
  std::vector<std::pair<std::string, std::string>> blocks_;
  std::vector<std::pair<std::string, std::filesystem::path>> files_;
  std::vector<std::pair<std::string, std::filesystem::path>> states_;
};

/// The folder of LIGGGHTS templates: $DESIGNER_TEMPLATES, else the repository's templates/.
[[nodiscard]] std::filesystem::path templates_folder();

}  // namespace designer::dem
