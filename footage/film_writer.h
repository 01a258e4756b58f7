#pragma once
// A grey film written straight through libavformat/libavcodec: FFVHUFF
// (lossless Huffman, plane prediction) in the container the file's
// extension names (film.mkv: Matroska). OpenCV's VideoWriter
// passes no codec options and turns grey into YUV for every fast lossless
// codec but FFV1, which costs ~22 ms a 1024 x 1280 noisy frame each way
// where FFVHUFF costs ~3-4 ms, for ~15 % more bytes. Any reader of
// FFmpeg's formats (OpenCV's VideoCapture, ffmpeg) decodes it to the same
// pixels.

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

namespace ejectid::footage {

class LosslessFilmWriter {
 public:
  // Throws std::runtime_error naming `path` when it cannot be written.
  LosslessFilmWriter(const std::filesystem::path& path, double fps, cv::Size size);
  ~LosslessFilmWriter();
  LosslessFilmWriter(const LosslessFilmWriter&) = delete;
  LosslessFilmWriter& operator=(const LosslessFilmWriter&) = delete;
  // One 8-bit grey frame of the size given; std::runtime_error otherwise.
  void Write(const cv::Mat& gray);
  // Flushes the encoder and closes the file; the destructor does it too,
  // without throwing.
  void Close();

 private:
  struct Av;
  std::unique_ptr<Av> av_;
  std::filesystem::path path_;
  cv::Size size_;
};

}  // namespace ejectid::footage
