/// \file
/// \brief Internal: per-thread scratch buffers that a stage reuses from call to call.
#pragma once

#include <memory>

namespace substation_perception
{
namespace core
{
namespace detail
{
/// The calling thread's instance of T (one per T and thread), on the heap. Why not a plain thread_local T:
/// in a shared library every access to a thread_local object is a __tls_get_addr call, and GCC propagates
/// its address into the helpers it is passed to, so each of their loops paid that call again (10 % of
/// PlaneSegmentation, measured with perf). Here the TLS slot is read once per call and the rest of the
/// code works through an ordinary reference.
template <typename T>
T& threadScratch()
{
  thread_local std::unique_ptr<T> instance;
  if (!instance) instance.reset(new T());
  return *instance;
}

}  // namespace detail
}  // namespace core
}  // namespace substation_perception
