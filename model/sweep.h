#pragma once
// Independent forward runs over a list of flight conditions on several
// threads: the simulations behind `ejectid envelope` (and its benchmark,
// model/envelope_benchmark.cc).

#include <cstddef>
#include <functional>
#include <vector>

#include "model/flight.h"
#include "model/run.h"

namespace ejectid::model {

// Runs RunDense(seat, p, flights[i], {}, t_end_s, dt_s) for every i on
// `threads` workers (at least 1), each taking the next condition when it is
// free. `done(i, run)`, if given, is called on the worker's thread as each
// run ends (distinct i may be handled at the same time). Returns the runs in
// the order of `flights`; the first exception thrown by `done` is rethrown
// after every worker has stopped.
std::vector<DenseRun> SweepFlights(const SeatDefinition& seat, const ParamVector<double>& p,
                                   const std::vector<Flight>& flights, double t_end_s, double dt_s,
                                   int threads,
                                   const std::function<void(std::size_t, const DenseRun&)>& done = {});

}  // namespace ejectid::model
