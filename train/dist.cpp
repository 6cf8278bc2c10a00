#include "train/dist.h"

#include <cstdlib>
#include <cstring>

#include "core/util/check.h"
#include "nn/autograd/ops.h"

#ifdef HOST3R_HAVE_MPI
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace host3r::train {

namespace {

bool launched_by_mpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr ||
         std::getenv("PMIX_RANK") != nullptr;
}

#ifdef HOST3R_HAVE_MPI
struct MpiSession {
  MpiSession() {
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (!initialized) MPI_Init(nullptr, nullptr);
  }
  ~MpiSession() {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
  }
};
#endif

}  // namespace

Communicator& Communicator::world() {
#ifdef HOST3R_HAVE_MPI
  if (launched_by_mpi()) {
    static MpiSession session;
    static Communicator comm = [] {
      int rank = 0, size = 1;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
      return Communicator(rank, size, true);
    }();
    return comm;
  }
#endif
  return self();
}

Communicator& Communicator::self() {
  static Communicator comm(0, 1, false);
  return comm;
}

void Communicator::broadcast(float* data, size_t n, int root) const {
#ifdef HOST3R_HAVE_MPI
  if (mpi_ && size_ > 1)
    for (size_t off = 0; off < n; off += size_t(1) << 28)
      MPI_Bcast(data + off, int(std::min(n - off, size_t(1) << 28)), MPI_FLOAT, root, MPI_COMM_WORLD);
#else
  (void)data, (void)n, (void)root;
#endif
}

void Communicator::allreduce_sum(float* data, size_t n) const {
#ifdef HOST3R_HAVE_MPI
  if (mpi_ && size_ > 1)
    for (size_t off = 0; off < n; off += size_t(1) << 28)
      MPI_Allreduce(MPI_IN_PLACE, data + off, int(std::min(n - off, size_t(1) << 28)), MPI_FLOAT, MPI_SUM,
                    MPI_COMM_WORLD);
#else
  (void)data, (void)n;
#endif
}

void Communicator::allreduce_sum(double* data, size_t n) const {
#ifdef HOST3R_HAVE_MPI
  if (mpi_ && size_ > 1) MPI_Allreduce(MPI_IN_PLACE, data, int(n), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
#else
  (void)data, (void)n;
#endif
}

void Communicator::barrier() const {
#ifdef HOST3R_HAVE_MPI
  if (mpi_ && size_ > 1) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void Communicator::broadcast_tensors(const std::vector<nn::Tensor>& tensors) const {
  if (size_ == 1) return;
  for (const nn::Tensor& t : tensors) {
    HOST3R_CHECK(t.is_contiguous());
    broadcast(t.data(), size_t(t.numel()));
  }
}

void Communicator::allreduce_sum_grads(const std::vector<nn::Tensor>& params, size_t bucket_floats) const {
  if (size_ == 1) return;
  // Which parameters have a gradient anywhere (ranks that skipped backward have none).
  std::vector<double> has(params.size(), 0.0);
  for (size_t i = 0; i < params.size(); ++i) has[i] = params[i].grad().defined() ? 1.0 : 0.0;
  allreduce_sum(has.data(), has.size());
  std::vector<nn::Tensor> grads;
  for (size_t i = 0; i < params.size(); ++i) {
    if (has[i] == 0.0) continue;
    nn::Tensor g = params[i].grad();
    if (!g.defined()) {
      // Make a zero gradient to take part in the sum: backward of 0 * sum(p) accumulates zeros.
      nn::Tensor p = params[i];
      nn::mul(nn::sum(p), 0.0f).backward();
      g = p.grad();
    }
    HOST3R_CHECK(g.is_contiguous());
    grads.push_back(g);
  }
  std::vector<float> bucket;
  bucket.reserve(bucket_floats);
  size_t first = 0;
  auto flush = [&](size_t end) {
    allreduce_sum(bucket.data(), bucket.size());
    size_t off = 0;
    for (size_t k = first; k < end; ++k) {
      float* d = grads[k].data();
      for (int64_t j = 0; j < grads[k].numel(); ++j) d[j] = bucket[off++];
    }
    bucket.clear();
    first = end;
  };
  for (size_t k = 0; k < grads.size(); ++k) {
    const float* d = grads[k].data();
    bucket.insert(bucket.end(), d, d + grads[k].numel());
    if (bucket.size() >= bucket_floats) flush(k + 1);
  }
  if (!bucket.empty()) flush(grads.size());
}

}  // namespace host3r::train
