#pragma once
// Pieces every HTML report of a results tree shares (sweep and optimum): the style, inline
// SVG, number cells, the build time, PDF printing, and a design's drawing and CAD files.

#include <filesystem>
#include <string>

#include "designer/params/FeedZoneSpec.hpp"

namespace designer::study::page {

/// The CSS of the reports (print-friendly).
[[nodiscard]] const char* style();

/// An SVG document as an element that can sit inside HTML.
[[nodiscard]] std::string inline_svg(const std::string& svg);

/// The last part of a parameter key: "phi_z_deg" for "barrel.phi_z_deg".
[[nodiscard]] std::string short_key(const std::string& key);

/// The value with `format`, or an empty cell for NaN.
[[nodiscard]] std::string number_cell(double value, const char* format = "{:.3f}");

/// The caveat on R (r_caveat) as a line of a report's answer box; empty when there is none.
[[nodiscard]] std::string caveat_line(const std::string& caveat);

/// "2026-12-14 21:55 UTC".
[[nodiscard]] std::string now_text();

/// A headless Chromium prints the HTML to PDF where one is installed (it is optional);
/// false if there is none or it failed.
bool print_pdf(const std::filesystem::path& html, const std::filesystem::path& pdf);

/// Writes the design's STEP, STL and GLB files and its study file under dir/sub/ and returns
/// the HTML that links them (or says why the export failed). `study_file` is copied as
/// sub/study.toml. When `published` (the report being rebuilt) holds sub/ with the same
/// study.toml and every file, those files are linked instead of exported again: a report
/// rebuild then costs no CAD. Deleting published/sub/ forces a new export.
[[nodiscard]] std::string design_files(const params::FeedZoneSpec& spec, const std::filesystem::path& study_file,
                                       const std::filesystem::path& dir, const std::string& sub,
                                       const std::filesystem::path& published = {});

}  // namespace designer::study::page
