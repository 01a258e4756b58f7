#pragma once
// Frames encoded on a thread of their own while the next ones are made:
// written in the order given, at most `capacity` waiting. An encoder's
// error is rethrown by the next Write() or by Finish().

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

namespace ejectid::footage {

class FrameWriterThread {
 public:
  FrameWriterThread(std::function<void(const cv::Mat&)> write, std::size_t capacity);
  ~FrameWriterThread();  // waits for the frames given (errors dropped: see Finish)
  FrameWriterThread(const FrameWriterThread&) = delete;
  FrameWriterThread& operator=(const FrameWriterThread&) = delete;
  // Copies `frame` into a buffer the encoder has finished with.
  void Write(const cv::Mat& frame);
  // Takes `frame` as it is.
  void Take(cv::Mat&& frame);
  // Waits until every frame is written; rethrows the encoder's error.
  void Finish();

 private:
  void Stop();
  void Loop();
  std::function<void(const cv::Mat&)> write_;
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<cv::Mat> queue_;
  std::vector<cv::Mat> spare_;  // written frames' buffers, for the next ones
  std::exception_ptr error_;
  bool done_ = false;
  std::thread thread_;  // last: starts once the rest is set up
};

}  // namespace ejectid::footage
