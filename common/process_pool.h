// Workers in forked processes, for work that threads of one process cannot
// run side by side.
//
// The case that needs it: Mesa's llvmpipe has one rasterizer per process (the
// screen every OSMesa context shares) and, with LP_NUM_THREADS=0, rasterizes a
// flushed scene on the calling thread while holding the screen's rast_mutex.
// Two rendering threads therefore take turns on the rasterizer; two processes
// each have their own. `wiser bench demos --workers threads|processes` shows
// the difference.
//
// The functions mirror parallel_for.h. Workers are numbered 0..; each takes
// the next item from a counter shared by all (index order), so results must
// not depend on which worker ran an item. A worker sends text to the caller
// with `post`; the caller's `on_message(worker, text)` runs on the calling
// thread, each worker's messages in the order it sent them. The workers die
// with the caller (PR_SET_PDEATHSIG), so a killed run leaves none behind.
//
// Errors: the text of the first exception a body threw is rethrown here as
// std::runtime_error once every worker has ended; a worker that ends any other
// way (a signal, an exit) is an error naming it and how it ended. After a
// failure no worker starts another item. An exception from on_message kills
// the workers and is rethrown.
//
// With one worker (jobs <= 1, or a single item) everything runs in this
// process: no fork, and exceptions pass through unchanged.
//
// Call it from a process whose other threads, if any, hold no locks the
// workers need: fork copies the calling thread only. A worker leaves with
// _exit, so it runs no exit handlers and flushes no stdio buffer it inherited;
// what a body writes to files it must close itself.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace wiser::common {

using PostMessage = std::function<void(const std::string& text)>;
using OnMessage = std::function<void(int worker, const std::string& text)>;

// Runs body(worker, post) once in each of `workers` processes (workers < 1
// counts as 1), all started together, and returns when all have ended.
void OnEachProcess(int workers,
                   const std::function<void(int worker, const PostMessage& post)>& body,
                   const OnMessage& on_message);

// Calls body(worker, item, post) for every item in [0, count), over
// min(jobs, count) worker processes.
void ProcessParallelFor(
    std::size_t count, int jobs,
    const std::function<void(int worker, std::size_t item, const PostMessage& post)>& body,
    const OnMessage& on_message);

}  // namespace wiser::common
