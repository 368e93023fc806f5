#pragma once

// A few threads that decode for one reader (LAZ chunks, E57 record runs); started once, so that a
// file of many small jobs does not pay a thread start per job. Jobs run in any order on any of
// the threads; the futures hand results back in the order the reader asks for them.

#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace pcvr::cloud::detail {

template <typename Decoded>
class DecodePool {
  public:
    explicit DecodePool(unsigned threads) {
        for (unsigned i = 0; i < threads; ++i) mThreads.emplace_back([this] { work(); });
    }
    ~DecodePool() {
        {
            std::lock_guard lock(mMutex);
            mStop = true;
        }
        mWake.notify_all();
        for (std::thread& t : mThreads) t.join();
    }
    DecodePool(const DecodePool&) = delete;
    DecodePool& operator=(const DecodePool&) = delete;

    /** Queues job; the pool's destructor waits for the jobs queued before it. */
    std::future<Decoded> submit(std::packaged_task<Decoded()> job) {
        std::future<Decoded> f = job.get_future();
        {
            std::lock_guard lock(mMutex);
            mJobs.push_back(std::move(job));
        }
        mWake.notify_one();
        return f;
    }

  private:
    void work() {
        for (;;) {
            std::packaged_task<Decoded()> job;
            {
                std::unique_lock lock(mMutex);
                mWake.wait(lock, [this] { return mStop || !mJobs.empty(); });
                if (mJobs.empty()) return;
                job = std::move(mJobs.front());
                mJobs.pop_front();
            }
            job();
        }
    }

    std::mutex mMutex;
    std::condition_variable mWake;
    std::deque<std::packaged_task<Decoded()>> mJobs;
    bool mStop = false;
    std::vector<std::thread> mThreads;
};

}  // namespace pcvr::cloud::detail
