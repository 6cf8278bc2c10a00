#pragma once
// One thread budget for every CPU kernel and every GEMM: a small pool of workers owned by this
// library. OpenBLAS always runs single-threaded inside a pool thread (large GEMMs are split
// into row or column blocks across the pool), so BLAS threads and kernel threads never coexist
// and never oversubscribe the cores. Workers spin only briefly after a job, then sleep on a
// futex (std::atomic::wait), so idle workers cost nothing on a shared machine; this is the
// measured reason for not using OpenMP's runtime, whose default active wait (and OpenBLAS's
// own spinning pool beside it) made small-op workloads 20-90x slower on this loaded 2-core box.
// Work is cut into fixed parts (one per thread); idle threads claim parts from a shared counter,
// so a worker that the OS has descheduled does not stall a job it has not started. Part
// boundaries depend only on the sizes and the thread count, so results are bit-identical for a
// fixed thread count whichever thread runs which part.
//
// The budget defaults to HOST3R_NUM_THREADS, else OMP_NUM_THREADS, else the core count.
#include <cstdint>

namespace host3r::nn {

void set_num_threads(int n);
int num_threads();
// True inside a pool job (nested parallel calls then run serially on the calling thread).
bool in_parallel();

// Runs task(ctx, part) for part in [0, parts), parts <= num_threads(), part 0 on the caller.
void parallel_run(int parts, void (*task)(void* ctx, int part), void* ctx);

// Convenience: f(part) for part in [0, parts).
template <typename F>
void parallel_parts(int parts, F&& f) {
  parallel_run(parts, [](void* ctx, int part) { (*static_cast<F*>(ctx))(part); }, &f);
}

}  // namespace host3r::nn
