#include "server/job_figures.h"

#include <fstream>

#include "offline/report_figures.h"

namespace segfill::server {

Status WriteJobFigures(const std::filesystem::path& dir, const std::string& label,
                       const v1::Segregation& segregation) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Internal("cannot create " + dir.string() + ": " + ec.message());
  std::vector<cli::Material> materials(1);
  materials[0].label = label;
  materials[0].source = label;
  materials[0].seg = segregation;
  const int nc = segregation.classes_size();
  const auto figures =
      cli::ReportFigures(materials, cli::DefaultProfileClasses(nc), cli::DefaultRatioPairs(nc));
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream out(dir / name, std::ios::binary);
    out << text;
    return static_cast<bool>(out);
  };
  for (const cli::Figure& f : figures) {
    if (!write(f.file, f.svg)) return Internal("cannot write " + (dir / f.file).string());
  }
  if (!write("index.html", cli::ReportHtml(materials, figures)))
    return Internal("cannot write " + (dir / "index.html").string());
  return OkStatus();
}

}  // namespace segfill::server
