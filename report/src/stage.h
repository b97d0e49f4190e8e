// The report being written: data files for gnuplot in a work folder, plots in a staging
// folder beside the final one, moved in by publish() with the page last.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace smc::report {

class Stage {
 public:
  // `out` is the final report folder; max_points the rows per data file (decimated).
  Stage(std::filesystem::path out, int max_points);
  ~Stage();  // removes the work and staging folders (what publish() did not move)
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;

  // Moves the plots into the final folder, then writes index.html there (atomically).
  void publish(const std::string& index_html);

  // Space-separated data file of columns (decimated to max_points rows), for gnuplot;
  // returns its path. Non-finite values are written as NaN.
  std::string data(const std::string& name, const std::vector<std::vector<double>>& columns);

  // Runs `body` (gnuplot commands after the terminal and output) into <name>.png, `width` x
  // `height` pixels, and returns the figure's HTML (or a note saying why there is no plot,
  // also added to warnings).
  std::string figure(const std::string& name, const std::string& body, const std::string& caption,
                     int width, int height);

  int plots = 0;                      // figures made
  std::vector<std::string> warnings;  // figures that could not be made: "<name>: <why>"

 private:
  std::filesystem::path final_, out_, work_;
  int max_points_;
};

}  // namespace smc::report
