/// \file
/// \brief Newest frame wins: a stage's subscription callbacks only hand the frame over, and its processing runs as a
/// callback of its own on the nodelet's queue, one at a time. A frame that arrives before its turn waits in a slot
/// of one, and a newer arrival replaces it, counted as dropped; so behind a slow stage no queue grows the latency (at
/// most the frame in processing and the one waiting), and roscpp's subscriber queues, emptied by cheap callbacks,
/// keep up. Processing inside the callback instead would hold that subscription (roscpp runs one callback of a
/// subscription at a time), and its backlog would be processed oldest first.
#pragma once

#include <ros/callback_queue_interface.h>

#include <boost/make_shared.hpp>
#include <boost/thread/mutex.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <utility>

namespace substation_perception
{
template <typename Frame>
class NewestWins
{
public:
  using Post = std::function<void(std::function<void()>)>;

  /// process: the stage's work on one frame; on_drop: a waiting frame was replaced (under the slot's lock: keep it
  /// short); post: queues a call (postTo() for a nodelet's queue). Call before the first admit().
  void init(std::function<void(const Frame&)> process, std::function<void()> on_drop, Post post)
  {
    process_ = std::move(process);
    on_drop_ = std::move(on_drop);
    post_ = std::move(post);
  }

  /// The frame to process next: replaces one still waiting; posts a run unless one is posted or running.
  void admit(Frame frame)
  {
    boost::mutex::scoped_lock lock(mutex_);
    if (waiting_ && on_drop_) on_drop_();
    waiting_.reset(new Frame(std::move(frame)));
    if (scheduled_) return;
    scheduled_ = true;
    lock.unlock();
    post_([this] { run(); });
  }

private:
  void run()
  {
    for (;;)
    {
      std::unique_ptr<Frame> frame;
      {
        boost::mutex::scoped_lock lock(mutex_);
        if (!waiting_)
        {
          scheduled_ = false;
          return;
        }
        frame = std::move(waiting_);
      }
      try
      {
        process_(*frame);
      }
      catch (...)
      {
        boost::mutex::scoped_lock lock(mutex_);
        scheduled_ = false;  // a throwing stage must not stop taking frames
        throw;
      }
    }
  }

  std::function<void(const Frame&)> process_;
  std::function<void()> on_drop_;
  Post post_;
  boost::mutex mutex_;
  bool scheduled_ = false;
  std::unique_ptr<Frame> waiting_;
};

namespace detail
{
class FunctionCallback : public ros::CallbackInterface
{
public:
  explicit FunctionCallback(std::function<void()> f) : f_(std::move(f)) {}
  CallResult call() override
  {
    f_();
    return Success;
  }

private:
  std::function<void()> f_;
};
}  // namespace detail

/// A Post onto a callback queue (a nodelet's: its node handle's getCallbackQueue()); owner: for removeByID.
inline std::function<void(std::function<void()>)> postTo(ros::CallbackQueueInterface* queue, const void* owner)
{
  return [queue, owner](std::function<void()> f)
  {
    queue->addCallback(boost::make_shared<detail::FunctionCallback>(std::move(f)),
                       static_cast<std::uint64_t>(reinterpret_cast<std::uintptr_t>(owner)));
  };
}

}  // namespace substation_perception
