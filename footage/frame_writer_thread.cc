#include "footage/frame_writer_thread.h"

#include <utility>

namespace ejectid::footage {

FrameWriterThread::FrameWriterThread(std::function<void(const cv::Mat&)> write, std::size_t capacity)
    : write_(std::move(write)), capacity_(capacity), thread_([this] { Loop(); }) {}

FrameWriterThread::~FrameWriterThread() { Stop(); }

void FrameWriterThread::Write(const cv::Mat& frame) {
  cv::Mat copy;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!spare_.empty()) {
      copy = std::move(spare_.back());
      spare_.pop_back();
    }
  }
  frame.copyTo(copy);
  Take(std::move(copy));
}

void FrameWriterThread::Take(cv::Mat&& frame) {
  std::unique_lock<std::mutex> lock(mutex_);
  room_.wait(lock, [this] { return queue_.size() < capacity_ || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.push_back(std::move(frame));
  lock.unlock();
  ready_.notify_one();
}

void FrameWriterThread::Finish() {
  Stop();
  if (error_) std::rethrow_exception(error_);
}

void FrameWriterThread::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (done_) return;
    done_ = true;
  }
  ready_.notify_one();
  thread_.join();
}

void FrameWriterThread::Loop() {
  while (true) {
    cv::Mat frame;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return done_ || !queue_.empty(); });
      if (queue_.empty()) return;
      frame = std::move(queue_.front());
      queue_.pop_front();
    }
    room_.notify_one();
    try {
      write_(frame);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
      queue_.clear();
      room_.notify_all();
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (spare_.size() < capacity_) spare_.push_back(std::move(frame));
  }
}

}  // namespace ejectid::footage
