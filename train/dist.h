#pragma once
// Data-parallel communication for `mpirun -np K host3r train ...`.
//
// Communicator::world() is the MPI world when the binary was built with MPI (HOST3R_HAVE_MPI)
// and launched by an MPI launcher (OMPI_COMM_WORLD_SIZE / PMI_SIZE / PMIX_RANK in the
// environment); otherwise a single process (rank 0 of 1) with no-op collectives. MPI is
// initialised on first use and finalised at exit. Communicator::self() is always the
// single-process communicator (used by tests to run a reference in one rank).
//
// The trainer uses it for: broadcasting the initial weights from rank 0, bucketed gradient
// allreduce (gradients flattened into ~4 MiB float buckets, summed, divided by the world
// size), a small allreduce of per-step scalars (loss sums, finite flags, stop requests), and
// barriers around rank-0 writes.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::train {

class Communicator {
 public:
  static Communicator& world();
  static Communicator& self();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_root() const { return rank_ == 0; }
  bool uses_mpi() const { return mpi_; }

  void broadcast(float* data, size_t n, int root = 0) const;
  void allreduce_sum(float* data, size_t n) const;
  void allreduce_sum(double* data, size_t n) const;
  void barrier() const;

  // Every tensor's values from rank 0 (contiguous tensors).
  void broadcast_tensors(const std::vector<nn::Tensor>& tensors) const;
  // Sum of the gradients of `params` over the ranks, in buckets of bucket_floats; a
  // parameter without a gradient contributes zeros (its gradient is created when any rank
  // has one).
  void allreduce_sum_grads(const std::vector<nn::Tensor>& params, size_t bucket_floats = size_t(1) << 20) const;

 private:
  Communicator(int rank, int size, bool mpi) : rank_(rank), size_(size), mpi_(mpi) {}
  int rank_, size_;
  bool mpi_;
};

}  // namespace host3r::train
