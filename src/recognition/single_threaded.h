#pragma once
/// \file
/// FAISS's calls for a handful of vectors in one thread (recognition's map and its IVF
/// training): FAISS opens an OpenMP team for an HNSW search or add, and an IVF add, whatever
/// the count, and waking the second thread cost more than the work (8 ms against 0.05 ms
/// for one query at 100k entries on 2 busy cores). The setting is the calling thread's own.

#include <omp.h>

namespace lidarpr::recognition {

class SingleThreaded {
 public:
  SingleThreaded() : saved_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~SingleThreaded() { omp_set_num_threads(saved_); }
  SingleThreaded(const SingleThreaded&) = delete;
  SingleThreaded& operator=(const SingleThreaded&) = delete;

 private:
  int saved_;
};

}  // namespace lidarpr::recognition
