#include "model/sweep.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

namespace ejectid::model {

std::vector<DenseRun> SweepFlights(const SeatDefinition& seat, const ParamVector<double>& p,
                                   const std::vector<Flight>& flights, double t_end_s, double dt_s,
                                   int threads,
                                   const std::function<void(std::size_t, const DenseRun&)>& done) {
  std::vector<DenseRun> runs(flights.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < flights.size();) {
      runs[i] = RunDense(seat, p, flights[i], {}, t_end_s, dt_s);
      if (!done) continue;
      try {
        done(i, runs[i]);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = flights.size();  // the others stop after their current run
      }
    }
  };
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(flights.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();  // this thread is the first worker
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return runs;
}

}  // namespace ejectid::model
