#pragma once
// Frames of a case's film, strictly in order (never by seeking: OpenCV's
// frame seeking is inexact): a video file through OpenCV's FFmpeg backend,
// or a folder of numbered PNG/JPEG frames. With read-ahead, a thread of its
// own decodes and greys the next frames while the caller works on one.

#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

namespace ejectid::footage {

class FilmReader {
 public:
  // Throws InputError naming the file when it is missing or cannot be
  // opened. `read_ahead` > 0: up to that many frames are decoded ahead.
  explicit FilmReader(const std::filesystem::path& film, int read_ahead = 0);
  ~FilmReader();
  FilmReader(const FilmReader&) = delete;
  FilmReader& operator=(const FilmReader&) = delete;
  // The next frame as 8-bit grey; false when it cannot be read (damaged,
  // or the end: see AtEnd()).
  bool Next(cv::Mat* gray);
  bool AtEnd() const { return ended_; }
  int AnnouncedFrames() const { return announced_; }  // 0: unknown
  const std::filesystem::path& path() const { return path_; }

 private:
  // One frame read, or a failure to read one.
  struct Read {
    bool ok = false, ended = false;
    cv::Mat gray;
  };
  Read ReadOne();  // the next frame, on the calling thread
  void ReadAhead();

  std::filesystem::path path_;
  cv::VideoCapture capture_;
  std::vector<std::filesystem::path> images_;
  cv::Size size_;
  int announced_ = 0, attempts_ = 0;
  bool ended_ = false;

  // Read-ahead: the reader thread fills `ahead_` up to `capacity_`.
  std::size_t capacity_ = 0;
  std::mutex mutex_;
  std::condition_variable filled_, drained_;
  std::deque<Read> ahead_;
  std::exception_ptr error_;
  bool stop_ = false, producer_ended_ = false;
  std::thread reader_;
};

}  // namespace ejectid::footage
