#pragma once
// Frames of a case's film, strictly in order (never by seeking: OpenCV's
// frame seeking is inexact): a video file through OpenCV's FFmpeg backend,
// or a folder of numbered PNG/JPEG frames.

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

namespace ejectid::footage {

class FilmReader {
 public:
  // Throws InputError naming the file when it is missing or cannot be opened.
  explicit FilmReader(const std::filesystem::path& film);
  // The next frame as 8-bit grey; false when it cannot be read (damaged,
  // or the end: see AtEnd()).
  bool Next(cv::Mat* gray);
  bool AtEnd() const;
  int AnnouncedFrames() const { return announced_; }  // 0: unknown
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  cv::VideoCapture capture_;
  std::vector<std::filesystem::path> images_;
  cv::Size size_;
  int announced_ = 0, returned_ = 0, attempts_ = 0;
  bool ended_ = false;
};

}  // namespace ejectid::footage
